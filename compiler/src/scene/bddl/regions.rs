//! `:regions`: each `(NAME (:target ENTITY) (:ranges ((x0 y0 x1 y1) ...)) (:yaw_rotation
//! ((a b))))` read into a [`RawRegion`], numbers checked (plain decimals only: no `nan`,
//! `inf`, `0.1.2`), `:rgba` ignored; then, once every entity is declared, named
//! `<target>_<NAME>` or dropped when its target is undeclared (`W0603`).

use super::importer::{snippet, DiagMut, Importer, RawRegion, IGNORED_REGION_KEYS};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Span};
use crate::scene::model::Region;
use crate::scene::sexpr::SExpr;

impl Importer<'_> {
    pub(super) fn number(&mut self, e: &SExpr) -> Option<f64> {
        let Some(t) = e.atom() else {
            self.err(
                Code::BddlBadNumber,
                e.span(),
                "expected a number, found a list",
                "not a number",
            );
            return None;
        };
        // Only plain decimal literals: Rust also parses `inf` and `NaN`, BDDL has neither.
        let plain = !t.is_empty()
            && t.chars()
                .all(|c| c.is_ascii_digit() || matches!(c, '-' | '+' | '.' | 'e' | 'E'))
            && t.chars().any(|c| c.is_ascii_digit());
        match t.parse::<f64>() {
            Ok(v) if plain && v.is_finite() => Some(v),
            _ => {
                self.err(
                    Code::BddlBadNumber,
                    e.span(),
                    format!("`{t}` is not a number"),
                    "expected a decimal number such as `0.25`",
                );
                None
            }
        }
    }

    /// `((a b c d) ...)` with `n` numbers per tuple.
    pub(super) fn tuples(
        &mut self,
        e: Option<&SExpr>,
        n: usize,
        key_span: Span,
        what: &str,
    ) -> Option<Vec<Vec<f64>>> {
        let Some(e) = e else {
            self.err(
                Code::BddlMalformed,
                key_span,
                format!("`{what}` has no value"),
                format!("expected a list of {n}-number tuples"),
            );
            return None;
        };
        let Some(list) = e.list() else {
            self.err(
                Code::BddlMalformed,
                e.span(),
                format!("`{what}` takes a list of tuples"),
                format!("expected `(({}))`", vec!["x"; n].join(" ")),
            );
            return None;
        };
        let mut out = Vec::new();
        let mut ok = true;
        for t in list {
            let Some(nums) = t.list() else {
                self.err(
                    Code::BddlMalformed,
                    t.span(),
                    format!("`{what}` entries are tuples of {n} numbers"),
                    "not a tuple",
                );
                ok = false;
                continue;
            };
            if nums.len() != n {
                self.err(
                    Code::BddlMalformed,
                    t.span(),
                    format!(
                        "`{what}` entries have {n} numbers, this one has {}",
                        nums.len()
                    ),
                    format!("expected {n} numbers"),
                );
                ok = false;
                continue;
            }
            let vals: Vec<Option<f64>> = nums.iter().map(|x| self.number(x)).collect();
            if vals.iter().any(Option::is_none) {
                ok = false;
                continue;
            }
            out.push(vals.into_iter().map(|v| v.expect("checked")).collect());
        }
        ok.then_some(out)
    }

    pub(super) fn region(&mut self, e: &SExpr) -> Option<RawRegion> {
        let Some(items) = e.list() else {
            self.err(
                Code::BddlMalformed,
                e.span(),
                "expected a region `(NAME (:target ENTITY) ...)`",
                "not a region",
            );
            return None;
        };
        let Some(local) = items.first().and_then(SExpr::atom) else {
            self.err(
                Code::BddlMalformed,
                e.span(),
                "a region needs a name",
                "expected `(NAME (:target ENTITY) ...)`",
            );
            return None;
        };
        let name_span = items[0].span();
        let mut r = RawRegion {
            local: local.to_string(),
            target: None,
            ranges: Vec::new(),
            yaw: None,
            span: e.span(),
            name_span,
        };
        let mut bad = false;
        for p in &items[1..] {
            bad |= !self.region_property(p, &mut r);
        }
        if r.target.is_none() {
            if !bad {
                self.err(
                    Code::BddlMalformed,
                    r.name_span.clone(),
                    format!("region `{local}` has no `:target`"),
                    "no target",
                )
                .set_help("say which fixture or object it belongs to: `(:target main_table)`");
            }
            return None;
        }
        if bad {
            return None;
        }
        Some(r)
    }

    /// One `(:key value)` of a region; false if it is malformed (the region is dropped).
    fn region_property(&mut self, p: &SExpr, r: &mut RawRegion) -> bool {
        let mut ok = true;
        let (Some(key), Some(pl)) = (p.head(), p.list()) else {
            self.err(
                Code::BddlMalformed,
                p.span(),
                format!(
                    "unexpected `{}` in region `{}`",
                    snippet(self.text, p.span()),
                    r.local
                ),
                "expected `(:key value)`",
            );
            return false;
        };
        let key_span = pl[0].span();
        match key.to_ascii_lowercase().as_str() {
            ":target" => match pl.get(1).and_then(SExpr::atom) {
                Some(t) if pl.len() == 2 => r.target = Some((t.to_string(), pl[1].span())),
                _ => {
                    self.err(
                        Code::BddlMalformed,
                        p.span(),
                        "`:target` takes one name",
                        "expected `(:target ENTITY)`",
                    );
                    ok = false;
                }
            },
            ":ranges" => match self.tuples(pl.get(1), 4, key_span, ":ranges") {
                Some(ts) => {
                    for (t, src) in ts.iter().zip(pl[1].list().unwrap_or(&[])) {
                        if t[0] > t[2] || t[1] > t[3] {
                            self.err(
                                Code::BddlMalformed,
                                src.span(),
                                "a range must be `(x_min y_min x_max y_max)`",
                                "a minimum exceeds its maximum",
                            )
                            .add_note("LIBERO samples uniformly between each minimum and maximum");
                            ok = false;
                        }
                        r.ranges.push([t[0], t[1], t[2], t[3]]);
                    }
                }
                None => ok = false,
            },
            ":yaw_rotation" => match self.tuples(pl.get(1), 2, key_span, ":yaw_rotation") {
                Some(ts) => {
                    if let Some(t) = ts.first() {
                        r.yaw = Some([t[0], t[1]]);
                    }
                    if ts.len() > 1 {
                        self.err(
                            Code::BddlIgnored,
                            pl[1].span(),
                            "only the first yaw range is used",
                            "several yaw ranges",
                        )
                        .add_note("LIBERO's samplers also use the first one");
                    }
                }
                None => ok = false,
            },
            k if IGNORED_REGION_KEYS.contains(&k) => {}
            _ => {
                self.err(
                    Code::BddlIgnored,
                    key_span,
                    format!("unknown region property `{key}`"),
                    "ignored",
                )
                .add_note("regions take `:target`, `:ranges` and `:yaw_rotation`");
            }
        }
        ok
    }

    pub(super) fn regions(&mut self, raw: Vec<RawRegion>) {
        for r in raw {
            let (target, tspan) = r.target.expect("regions without target were dropped");
            if self.scene.entity(&target).is_none() {
                let names: Vec<String> = self.scene.entities().map(|e| e.name.clone()).collect();
                let d = self.err(
                    Code::BddlUndeclaredTarget,
                    tspan,
                    format!(
                        "region `{}` targets `{target}`, which is not declared",
                        r.local
                    ),
                    "not a fixture or object of this problem",
                );
                d.notes
                    .push(format!("the region `{target}_{}` is dropped", r.local));
                if let Some(s) = did_you_mean(&target, names.iter().map(String::as_str)) {
                    d.help = Some(format!("did you mean `{s}`?"));
                }
                self.dropped_regions.push(format!("{target}_{}", r.local));
                continue;
            }
            let name = format!("{target}_{}", r.local);
            if let Some(prev) = self
                .scene
                .decl_span(&name)
                .or_else(|| self.scene.has_name(&name).then_some(0..0))
            {
                let (msg, first) = if self.scene.entity(&name).is_some() {
                    (
                        format!("region `{name}` has the same name as an object"),
                        "the object",
                    )
                } else {
                    (
                        format!("region `{name}` is declared twice"),
                        "first declared here",
                    )
                };
                self.err(Code::BddlDuplicate, r.name_span.clone(), msg, "this region")
                    .add_label(prev, first)
                    .notes
                    .push("the first declaration is kept".into());
                continue;
            }
            self.scene.regions.push(Region {
                name,
                local: r.local,
                target,
                ranges: r.ranges,
                yaw: r.yaw,
                span: Some(r.span),
            });
        }
    }
}
