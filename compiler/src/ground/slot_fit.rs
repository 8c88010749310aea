//! Fitting each referent of an argument to its parameter's types (see `typing`): a
//! refined or lifted name replaces the referent, with the reason as evidence; several
//! fitting regions are `E0201` ("which part of the caddy?", one fix per region), no fit is
//! `E0301` with the types the thing has and the things of the scene that would fit.

use super::affordance::satisfies;
use super::grounder::Grounder;
use super::model::Bound;
use super::referents::RefKind;
use super::typing::{fit, Fit};
use crate::diag::{Code, Span};
use crate::instr::ast::NounPhrase;
use crate::vocab::{Param, Primitive};

impl Grounder<'_> {
    /// Fit each referent to the parameter's types (refining or lifting); errors are
    /// reported and give `None`.
    pub(super) fn type_all(
        &mut self,
        prim: &Primitive,
        p: &Param,
        bs: Vec<Bound>,
        np: &NounPhrase,
    ) -> Option<Vec<Bound>> {
        let mut out = Vec::new();
        let mut ok = true;
        for mut b in bs {
            match fit(&b.name, &p.types, &self.world) {
                Fit::Direct => out.push(b),
                Fit::Refined(r) => {
                    b.evidence.push(format!(
                        "`{}` is where things go when `{}` is named as a {}",
                        r,
                        b.name,
                        p.types.join(" or ")
                    ));
                    b.name = r;
                    out.push(b);
                }
                Fit::Lifted(o) => {
                    b.evidence.push(format!(
                        "`{}` belongs to `{o}`, which is {}",
                        b.name,
                        p.types.join(" or ")
                    ));
                    b.name = o;
                    out.push(b);
                }
                Fit::Driven(d) => {
                    let why = format!(
                        "`{}` drives `{d}`, which is {}",
                        b.name,
                        p.types.join(" or ")
                    );
                    let span = b.span.clone().unwrap_or_else(|| np.span());
                    let dg = self
                        .rep
                        .diag(
                            Code::ControlStandsForDevice,
                            format!("`{}` acts on `{d}`: {why}", prim.name),
                            &span,
                            format!("means `{d}` here"),
                        )
                        .with_note("a plan names the device a control drives, never the control");
                    self.rep.push(dg);
                    b.evidence.push(why);
                    b.name = d;
                    out.push(b);
                }
                Fit::DrivenAmbiguous(ds) => {
                    ok = false;
                    let span = b.span.clone().unwrap_or_else(|| np.span());
                    let dg = self
                        .rep
                        .diag(
                            Code::GroundAmbiguous,
                            format!(
                                "`{}` drives {} things of this scene that are {}: {}",
                                b.name,
                                ds.len(),
                                p.types.join(" or "),
                                ds.join(", ")
                            ),
                            &span,
                            "which one?",
                        )
                        .with_help("name the device itself");
                    self.rep.push(dg);
                }
                Fit::RefineAmbiguous(rs) => {
                    ok = false;
                    let span = b.span.clone().unwrap_or_else(|| np.span());
                    let mut dg = self
                        .rep
                        .diag(
                            Code::GroundAmbiguous,
                            format!(
                                "which part of `{}`? {} of its regions are {}",
                                b.name,
                                rs.len(),
                                p.types.join(" or ")
                            ),
                            &span,
                            "ambiguous",
                        )
                        .with_note(format!("`{}` needs {}", prim.name, p.types.join(" or ")));
                    let owner_noun = self
                        .world
                        .get(&b.name)
                        .map(|r| r.noun())
                        .unwrap_or_default();
                    let mut helps = Vec::new();
                    for r in &rs {
                        if let Some(rr) = self.world.get(r) {
                            let text = format!("the {} of the {owner_noun}", rr.noun());
                            helps.push(format!("`{text}`"));
                            if self.rep.spans {
                                dg = dg.with_fix(
                                    self.rep.source,
                                    span.clone(),
                                    text,
                                    format!("to mean `{r}`"),
                                );
                            }
                        }
                    }
                    dg = dg.with_help(format!("say {}", helps.join(" or ")));
                    self.rep.push(dg);
                }
                Fit::No => {
                    ok = false;
                    let span = b.span.clone().unwrap_or_else(|| np.span());
                    self.report_type(prim, p, &b.name, &span);
                }
            }
        }
        ok.then_some(out)
    }

    /// E0301: `name` lacks the types of `p`.
    fn report_type(&mut self, prim: &Primitive, p: &Param, name: &str, span: &Span) {
        let scene = self.scene();
        let vocab = self.vocab();
        let have = self.world.types_of(name);
        let want = p.types.join(" or ");
        let what = self.world.label(name);
        let mut dg = self
            .rep
            .diag(
                Code::TypeMismatch,
                format!(
                    "`{}` needs its {} to be {want}, but {what} is not",
                    prim.name, p.name,
                ),
                span,
                format!("not {want}"),
            )
            .with_note(format!("`{name}` is {}", have.join(", ")));
        // A default region the category declares but the scene lacks.
        if let Some(e) = scene.entity(name) {
            if let Some(c) = vocab.category(&e.category) {
                for r in &c.regions {
                    if r.default_for.iter().any(|t| p.types.contains(t))
                        && scene.region(&format!("{name}_{}", r.name)).is_none()
                    {
                        dg = dg.with_note(format!("its category has a region `{}` for that, but the scene does not declare `{name}_{}`", r.name, r.name));
                    }
                }
            }
        }
        let fitting: Vec<String> = self
            .world
            .refs
            .iter()
            .filter(|r| r.kind != RefKind::TableRegion)
            .filter(|r| satisfies(&self.world.types_of(&r.name), &p.types, vocab))
            .map(|r| r.label())
            .collect();
        if fitting.is_empty() {
            dg = dg.with_help(format!("nothing in this scene is {want}"));
        } else {
            let more = if fitting.len() > 6 {
                format!(" and {} more", fitting.len() - 6)
            } else {
                String::new()
            };
            dg = dg.with_help(format!(
                "things in this scene that are {want}: {}{more}",
                fitting
                    .iter()
                    .take(6)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        self.rep.push(dg);
    }
}
