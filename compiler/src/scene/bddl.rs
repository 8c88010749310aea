//! The importer for LIBERO's BDDL task files.
//!
//! Two layers: [`super::sexpr`] reads the text into s-expressions with byte spans (never
//! failing), then [`import`] walks LIBERO's sections:
//!
//! ```text
//! (define (problem NAME)
//!   (:domain robosuite)
//!   (:language free text ...)
//!   (:regions (NAME (:target ENTITY) (:ranges ((x0 y0 x1 y1) ...)) (:yaw_rotation ((a b))) ) ...)
//!   (:fixtures a b - category ...)
//!   (:objects a b - category ...)
//!   (:obj_of_interest name ...)
//!   (:init (Pred arg ...) ...)
//!   (:goal (And (Pred arg ...) ...)))      ; or a single atom
//! ```
//!
//! A region's full name is `<target>_<name>`. Problems get `E06xx` errors / `W06xx`
//! warnings with spans; the importer keeps everything it understood. As LIBERO's loader
//! does, init atoms that name undeclared things are dropped with a warning; in the goal
//! they are errors. The returned scene keeps the invariant of [`crate::scene`]: unique
//! names, atoms over declared names only.

use super::model::{Atom, Entity, EntityKind, Region, Scene, SceneOrigin};
use super::sexpr::{self, SExpr};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Diagnostic, SourceId, Sources, Span};
use std::collections::BTreeMap;

/// BDDL's section keywords (LIBERO's `robosuite` domain).
pub const SECTIONS: [&str; 8] = [
    ":domain",
    ":language",
    ":regions",
    ":fixtures",
    ":objects",
    ":obj_of_interest",
    ":init",
    ":goal",
];

/// The predicates LIBERO evaluates, in BDDL spelling, with their arity.
pub const PREDICATES: [(&str, usize); 7] = [
    ("On", 2),
    ("In", 2),
    ("Open", 1),
    ("Close", 1),
    ("Turnon", 1),
    ("Turnoff", 1),
    ("Up", 1),
];

/// Region properties LIBERO reads that the scene model does not keep (no diagnostic).
const IGNORED_REGION_KEYS: [&str; 1] = [":rgba"];

/// Import a BDDL task file. `id` becomes [`Scene::id`] (conventionally the file stem).
/// Never panics; the scene holds everything that could be understood.
pub fn import(text: &str, source: SourceId, id: &str) -> (Scene, Vec<Diagnostic>) {
    let mut imp = Importer {
        source,
        text,
        diags: Vec::new(),
        scene: Scene::default(),
        seen: BTreeMap::new(),
        interest: Vec::new(),
        dropped_regions: Vec::new(),
    };
    imp.scene.id = id.to_string();
    imp.scene.source = Some(source);
    let (exprs, diags) = sexpr::read(text, source, &SECTIONS, 2);
    imp.diags.extend(diags);
    imp.run(&exprs);
    (imp.scene, imp.diags)
}

/// Read and import a `.bddl` file, registering its text in `sources`. The scene's id is the
/// file stem and its origin the path. `None` only if the file cannot be read (`E0001`).
pub fn load(path: &std::path::Path, sources: &mut Sources) -> (Option<Scene>, Vec<Diagnostic>) {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            let d = Diagnostic::new(
                Code::IoRead,
                format!("cannot read `{}`: {e}", path.display()),
            );
            return (None, vec![d]);
        }
    };
    let id = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let src = sources.add(path.display().to_string(), text.clone());
    let (mut scene, diags) = import(&text, src, &id);
    scene.origin = Some(SceneOrigin::Bddl {
        path: path.display().to_string(),
    });
    (Some(scene), diags)
}

/// A region as declared, before its target is checked.
struct RawRegion {
    local: String,
    target: Option<(String, Span)>,
    ranges: Vec<[f64; 4]>,
    yaw: Option<[f64; 2]>,
    span: Span,
    name_span: Span,
}

struct Importer<'a> {
    source: SourceId,
    text: &'a str,
    diags: Vec<Diagnostic>,
    scene: Scene,
    /// Sections seen, with the span of their head (for duplicate-section warnings).
    seen: BTreeMap<String, Span>,
    /// `:obj_of_interest` names with their spans, checked once everything is declared.
    interest: Vec<(String, Span)>,
    /// Full names of regions dropped because their target is undeclared.
    dropped_regions: Vec<String>,
}

impl<'a> Importer<'a> {
    fn err(
        &mut self,
        code: Code,
        span: Span,
        msg: impl Into<String>,
        label: impl Into<String>,
    ) -> &mut Diagnostic {
        self.diags
            .push(Diagnostic::new(code, msg).at(self.source, span, label));
        self.diags.last_mut().expect("just pushed")
    }

    fn run(&mut self, exprs: &[SExpr]) {
        let mut define: Option<&SExpr> = None;
        // Sections that follow the problem's closing `)`: a `)` too many closed it early.
        let mut late: Vec<&SExpr> = Vec::new();
        for e in exprs {
            if define.is_none() && e.head().is_some_and(|h| h.eq_ignore_ascii_case("define")) {
                define = Some(e);
            } else if let (Some(d), Some(h)) = (define, e.head()) {
                if SECTIONS.contains(&h.to_ascii_lowercase().as_str()) {
                    if late.is_empty() {
                        let close = d.span().end.saturating_sub(1)..d.span().end;
                        self.err(
                            Code::BddlUnexpectedParen,
                            close,
                            "the problem is closed before its last sections",
                            "this `)` ends the problem",
                        )
                        .add_label(
                            e.span().start..e.span().start + 1 + h.len(),
                            "this section comes after it",
                        )
                        .set_help("remove the `)` that closes the problem early")
                        .add_note("the later sections are read as part of the problem");
                    }
                    late.push(e);
                } else {
                    self.err(
                        Code::BddlNotProblem,
                        e.span(),
                        "content outside `(define ...)`",
                        "this is after the problem",
                    )
                    .set_help("a BDDL file holds exactly one `(define (problem NAME) ...)`");
                }
            } else {
                let what = if define.is_some() {
                    "after the problem"
                } else {
                    "before the problem"
                };
                self.err(
                    Code::BddlNotProblem,
                    e.span(),
                    "content outside `(define ...)`",
                    format!("this is {what}"),
                )
                .set_help("a BDDL file holds exactly one `(define (problem NAME) ...)`");
            }
        }
        let Some(define) = define else {
            let span = 0..self.text.len().min(first_char_len(self.text));
            self.err(
                Code::BddlNotProblem,
                span,
                "this is not a BDDL problem",
                "expected `(define (problem NAME) ...)`",
            );
            return;
        };
        let items = define.list().unwrap_or(&[]);
        let mut raw_regions = Vec::new();
        let mut init = Vec::new();
        let mut goal = Vec::new();
        let mut goal_seen = false;
        let mut rest = &items[1..];
        match rest.first() {
            Some(p) if p.head().is_some_and(|h| h.eq_ignore_ascii_case("problem")) => {
                match p.list().and_then(|l| l.get(1)).and_then(SExpr::atom) {
                    Some(name) => self.scene.problem = Some(name.to_string()),
                    None => {
                        self.err(
                            Code::BddlMalformed,
                            p.span(),
                            "`(problem ...)` has no name",
                            "expected `(problem NAME)`",
                        );
                    }
                }
                rest = &rest[1..];
            }
            _ => {
                let at = items[0].span();
                self.err(
                    Code::BddlNotProblem,
                    at,
                    "the problem has no `(problem NAME)`",
                    "expected `(problem NAME)` after this",
                );
            }
        }
        for sec in rest.iter().chain(late.iter().copied()) {
            let Some(head) = sec.head() else {
                self.err(
                    Code::BddlMalformed,
                    sec.span(),
                    "expected a section such as `(:objects ...)`",
                    "not a section",
                );
                continue;
            };
            let key = head.to_ascii_lowercase();
            let head_span = sec.list().expect("has a head")[0].span();
            let body = &sec.list().expect("has a head")[1..];
            if !SECTIONS.contains(&key.as_str()) {
                let hint = did_you_mean(&key, SECTIONS);
                let d = self.err(
                    Code::BddlUnknownSection,
                    head_span,
                    format!("unknown section `{head}`"),
                    "skipped",
                );
                if let Some(h) = hint {
                    d.help = Some(format!("did you mean `{h}`?"));
                }
                continue;
            }
            if let Some(prev) = self.seen.get(&key).cloned() {
                if key != ":language" && key != ":domain" {
                    self.err(
                        Code::BddlDuplicateSection,
                        head_span.clone(),
                        format!("section `{head}` appears twice"),
                        "second occurrence",
                    )
                    .add_label(prev, "first occurrence")
                    .notes
                    .push("the entries of both are used".into());
                }
            }
            self.seen.insert(key.clone(), head_span.clone());
            match key.as_str() {
                ":domain" => {}
                ":language" => self.language(sec, body),
                ":regions" => {
                    for r in body {
                        if let Some(r) = self.region(r) {
                            raw_regions.push(r);
                        }
                    }
                }
                ":fixtures" => self.entities(body, EntityKind::Fixture, sec.span()),
                ":objects" => self.entities(body, EntityKind::Object, sec.span()),
                ":obj_of_interest" => {
                    for o in body {
                        match o.atom() {
                            Some(a) => self.interest.push((a.to_string(), o.span())),
                            None => {
                                self.err(
                                    Code::BddlMalformed,
                                    o.span(),
                                    "expected a name",
                                    "not a name",
                                );
                            }
                        }
                    }
                    // Checked after the declarations are known (the order of sections is free).
                }
                ":init" => {
                    for a in body {
                        if let Some(at) = self.atom(a) {
                            init.push(at);
                        }
                    }
                }
                ":goal" => {
                    goal_seen = true;
                    self.goal(sec, body, &mut goal);
                }
                _ => unreachable!("filtered by SECTIONS"),
            }
        }
        let define_head = items[0].span();
        for (key, required) in [
            (":objects", true),
            (":init", true),
            (":goal", true),
            (":language", false),
        ] {
            if self.seen.contains_key(key) || (key == ":goal" && goal_seen) {
                continue;
            }
            if required {
                self.err(
                    Code::BddlMissingSection,
                    define_head.clone(),
                    format!("the problem has no `({key} ...)` section"),
                    "in this problem",
                )
                .set_help(format!("add `({key} ...)`"));
            } else {
                self.err(
                    Code::BddlNoLanguage,
                    define_head.clone(),
                    "the task has no `(:language ...)` instruction",
                    "in this problem",
                )
                .set_help("add `(:language put the mug on the plate)` to say what the task is");
            }
        }
        self.check_entities();
        self.regions(raw_regions);
        self.scene_atoms(init, goal);
        self.interest();
    }

    fn language(&mut self, sec: &SExpr, body: &[SExpr]) {
        if body.is_empty() {
            self.err(
                Code::BddlNoLanguage,
                sec.span(),
                "`(:language)` is empty",
                "no instruction here",
            );
            return;
        }
        let start = body[0].span().start;
        let end = body[body.len() - 1].span().end;
        let text: Vec<&str> = self.text[start..end].split_whitespace().collect();
        self.scene.language = Some(text.join(" "));
        self.scene.language_span = Some(start..end);
    }

    fn number(&mut self, e: &SExpr) -> Option<f64> {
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
    fn tuples(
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

    fn region(&mut self, e: &SExpr) -> Option<RawRegion> {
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
            let (Some(key), Some(pl)) = (p.head(), p.list()) else {
                self.err(
                    Code::BddlMalformed,
                    p.span(),
                    format!(
                        "unexpected `{}` in region `{local}`",
                        snippet(self.text, p.span())
                    ),
                    "expected `(:key value)`",
                );
                bad = true;
                continue;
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
                        bad = true;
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
                                .add_note(
                                    "LIBERO samples uniformly between each minimum and maximum",
                                );
                                bad = true;
                            }
                            r.ranges.push([t[0], t[1], t[2], t[3]]);
                        }
                    }
                    None => bad = true,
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
                    None => bad = true,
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

    fn entities(&mut self, body: &[SExpr], kind: EntityKind, sec_span: Span) {
        let mut pending: Vec<(String, Span)> = Vec::new();
        let mut i = 0;
        while i < body.len() {
            let e = &body[i];
            let Some(a) = e.atom() else {
                self.err(
                    Code::BddlMalformed,
                    e.span(),
                    "expected names followed by `- category`",
                    "unexpected list",
                );
                i += 1;
                continue;
            };
            if a == "-" {
                match body.get(i + 1).and_then(SExpr::atom) {
                    Some(cat) if cat != "-" => {
                        if pending.is_empty() {
                            self.err(
                                Code::BddlMalformed,
                                e.span(),
                                format!("`- {cat}` has no names before it"),
                                "nothing declared here",
                            );
                        }
                        for (name, span) in pending.drain(..) {
                            let ent = Entity {
                                name,
                                category: cat.to_string(),
                                kind,
                                span: Some(span),
                            };
                            match kind {
                                EntityKind::Fixture => self.scene.fixtures.push(ent),
                                EntityKind::Object => self.scene.objects.push(ent),
                            }
                        }
                        i += 2;
                    }
                    _ => {
                        self.err(
                            Code::BddlMalformed,
                            e.span(),
                            "`-` must be followed by a category",
                            "no category after this",
                        );
                        pending.clear();
                        i += 1;
                    }
                }
                continue;
            }
            pending.push((a.to_string(), e.span()));
            i += 1;
        }
        if let Some((first, span)) = pending.first() {
            let span = span.start..pending.last().expect("non-empty").1.end;
            let _ = sec_span;
            self.err(
                Code::BddlMalformed,
                span,
                format!("`{first}` has no category"),
                "expected `- category` after these names",
            )
            .set_help(format!(
                "write `{} - CATEGORY`",
                pending
                    .iter()
                    .map(|p| p.0.as_str())
                    .collect::<Vec<_>>()
                    .join(" ")
            ));
        }
    }

    fn check_entities(&mut self) {
        let mut seen: BTreeMap<String, Option<Span>> = BTreeMap::new();
        let mut keep_f = Vec::new();
        let mut keep_o = Vec::new();
        let all: Vec<Entity> = self
            .scene
            .fixtures
            .drain(..)
            .chain(self.scene.objects.drain(..))
            .collect();
        for e in all {
            if let Some(prev) = seen.get(&e.name) {
                let mut d = Diagnostic::new(
                    Code::BddlDuplicate,
                    format!("`{}` is declared twice", e.name),
                )
                .at(
                    self.source,
                    e.span.clone().unwrap_or(0..0),
                    "declared again here",
                )
                .with_note("the first declaration is kept");
                if let Some(p) = prev {
                    d = d.with_label(self.source, p.clone(), "first declared here");
                }
                self.diags.push(d);
                continue;
            }
            seen.insert(e.name.clone(), e.span.clone());
            match e.kind {
                EntityKind::Fixture => keep_f.push(e),
                EntityKind::Object => keep_o.push(e),
            }
        }
        self.scene.fixtures = keep_f;
        self.scene.objects = keep_o;
    }

    fn regions(&mut self, raw: Vec<RawRegion>) {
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

    /// `(Pred arg ...)`: checks shape, predicate and arity (names are checked later).
    fn atom(&mut self, e: &SExpr) -> Option<(Atom, Span, Vec<Span>)> {
        let Some(items) = e.list() else {
            self.err(
                Code::BddlMalformed,
                e.span(),
                "expected an atom `(Predicate arg ...)`",
                "not an atom",
            );
            return None;
        };
        let Some(pred) = items.first().and_then(SExpr::atom) else {
            self.err(
                Code::BddlMalformed,
                e.span(),
                "an atom starts with a predicate name",
                "expected `(Predicate arg ...)`",
            );
            return None;
        };
        let mut args = Vec::new();
        let mut spans = Vec::new();
        for a in &items[1..] {
            match a.atom() {
                Some(t) => {
                    args.push(t.to_string());
                    spans.push(a.span());
                }
                None => {
                    self.err(
                        Code::BddlMalformed,
                        a.span(),
                        "atom arguments are names",
                        "nested lists are not allowed here",
                    );
                    return None;
                }
            }
        }
        let pspan = items[0].span();
        let Some(&(canon, arity)) = PREDICATES
            .iter()
            .find(|(p, _)| p.eq_ignore_ascii_case(pred))
        else {
            let hint = did_you_mean(pred, PREDICATES.iter().map(|p| p.0));
            let d = self.err(
                Code::BddlUnknownPredicate,
                pspan,
                format!("unknown predicate `{pred}`"),
                "not a LIBERO predicate",
            );
            d.notes.push(format!(
                "LIBERO evaluates {}",
                PREDICATES
                    .iter()
                    .map(|p| format!("`{}`", p.0))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            if let Some(h) = hint {
                d.help = Some(format!("did you mean `{h}`?"));
            }
            return None;
        };
        if args.len() != arity {
            self.err(
                Code::BddlArity,
                e.span(),
                format!(
                    "`{canon}` takes {arity} argument{}, found {}",
                    if arity == 1 { "" } else { "s" },
                    args.len()
                ),
                format!("expected {arity}"),
            );
            return None;
        }
        Some((Atom::new(canon, args), e.span(), spans))
    }

    fn goal(&mut self, sec: &SExpr, body: &[SExpr], out: &mut Vec<(Atom, Span, Vec<Span>)>) {
        match body {
            [] => {
                self.err(
                    Code::BddlMalformed,
                    sec.span(),
                    "`(:goal)` is empty",
                    "expected `(:goal (And ...))`",
                );
            }
            [one] => match one.head() {
                Some(h) if h.eq_ignore_ascii_case("and") => {
                    if one.list().expect("has head").len() == 1 {
                        self.err(Code::BddlMalformed, one.span(), "the goal is empty", "nothing to achieve")
                            .add_note("an empty conjunction holds from the start: the task would be solved by doing nothing");
                    }
                    for a in &one.list().expect("has head")[1..] {
                        if let Some(at) = self.atom(a) {
                            out.push(at);
                        }
                    }
                }
                Some(h)
                    if ["or", "not", "imply", "forall", "exists"]
                        .contains(&h.to_ascii_lowercase().as_str()) =>
                {
                    let hs = one.list().expect("has head")[0].span();
                    self.err(Code::BddlMalformed, hs, format!("`{h}` goals are not supported"), "only a conjunction of atoms")
                        .add_note("nsvla plans reach a conjunction of atoms: write `(And atom ...)` or a single atom");
                }
                _ => {
                    if let Some(at) = self.atom(one) {
                        out.push(at);
                    }
                }
            },
            [_, second, ..] => {
                self.err(
                    Code::BddlMalformed,
                    second.span(),
                    "`(:goal ...)` holds one expression",
                    "unexpected",
                )
                .set_help("wrap the atoms in `(And ...)`");
            }
        }
    }

    fn scene_atoms(
        &mut self,
        init: Vec<(Atom, Span, Vec<Span>)>,
        goal: Vec<(Atom, Span, Vec<Span>)>,
    ) {
        for (in_goal, atoms) in [(false, init), (true, goal)] {
            for (atom, span, arg_spans) in atoms {
                let mut ok = true;
                for (arg, aspan) in atom.args.iter().zip(arg_spans) {
                    if self.scene.has_name(arg) {
                        continue;
                    }
                    ok = false;
                    let hint = did_you_mean(arg, self.all_names().iter().map(String::as_str));
                    let (code, label) = if in_goal {
                        (
                            Code::BddlUndeclaredInGoal,
                            "not declared: the goal cannot be checked",
                        )
                    } else {
                        (
                            Code::BddlUndeclaredInInit,
                            "not declared: this atom is dropped",
                        )
                    };
                    let dropped = self.dropped_regions.contains(arg);
                    let d = self.err(
                        code,
                        aspan,
                        format!("`{arg}` is not a declared object, fixture or region"),
                        label,
                    );
                    d.notes.push(format!("in `{atom}`"));
                    if dropped {
                        d.notes.push(format!(
                            "`{arg}` was dropped because its `:target` is not declared"
                        ));
                    }
                    if let Some(h) = hint {
                        d.help = Some(format!("did you mean `{h}`?"));
                    }
                }
                if ok {
                    if in_goal {
                        self.scene.goal.push(atom);
                        self.scene.goal_spans.push(span);
                    } else {
                        self.scene.init.push(atom);
                        self.scene.init_spans.push(span);
                    }
                }
            }
        }
    }

    fn interest(&mut self) {
        for (o, span) in std::mem::take(&mut self.interest) {
            if self.scene.has_name(&o) {
                self.scene.obj_of_interest.push(o);
            } else {
                let hint = did_you_mean(&o, self.all_names().iter().map(String::as_str));
                let d = self.err(
                    Code::BddlUndeclaredInterest,
                    span,
                    format!("object of interest `{o}` is not declared"),
                    "unknown name (dropped)",
                );
                if let Some(h) = hint {
                    d.help = Some(format!("did you mean `{h}`?"));
                }
            }
        }
    }

    fn all_names(&self) -> Vec<String> {
        self.scene
            .entities()
            .map(|e| e.name.clone())
            .chain(self.scene.regions.iter().map(|r| r.name.clone()))
            .collect()
    }
}

/// In-place builders for a diagnostic already pushed (the importer's `err` returns
/// `&mut Diagnostic`).
trait DiagMut {
    fn set_help(&mut self, h: impl Into<String>) -> &mut Self;
    fn add_note(&mut self, n: impl Into<String>) -> &mut Self;
    /// A secondary label in the same source as the primary one.
    fn add_label(&mut self, span: Span, msg: impl Into<String>) -> &mut Self;
}

impl DiagMut for Diagnostic {
    fn set_help(&mut self, h: impl Into<String>) -> &mut Self {
        self.help = Some(h.into());
        self
    }
    fn add_note(&mut self, n: impl Into<String>) -> &mut Self {
        self.notes.push(n.into());
        self
    }
    fn add_label(&mut self, span: Span, msg: impl Into<String>) -> &mut Self {
        let source = self.primary.as_ref().map(|p| p.source).unwrap_or_default();
        self.secondary.push(crate::diag::Label {
            source,
            span,
            message: msg.into(),
        });
        self
    }
}

fn first_char_len(s: &str) -> usize {
    s.chars().next().map(char::len_utf8).unwrap_or(0)
}

fn snippet(text: &str, span: Span) -> String {
    let s = &text[span];
    if s.len() > 24 {
        let mut end = 24;
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}...", &s[..end])
    } else {
        s.to_string()
    }
}
