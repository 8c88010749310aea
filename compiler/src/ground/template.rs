//! The scene-template route: filling a slot the sentence left empty from what the scene
//! affords ("put the bowl inside" after "open the top drawer"), and the region that
//! realises a spatial relation (`place_rel`'s `target`).
//!
//! Rules, in order:
//! 1. a slot that accepts a `Region`, in a step with a spatial relation keyword
//!    (`right_of`, ...) and a reference, gets the scene region realising
//!    "`<relation> <reference>`" (`spatial::region_for`);
//! 2. otherwise the last thing a previous step opened, if it fits the slot;
//! 3. otherwise the one thing of the scene that fits the slot (directly or through its
//!    default region), other than what the step already names;
//! 4. otherwise an error: nothing fits (`E0302`), or several do (`E0303`, listing them).
//!
//! A filled slot is reported as a note (`N0301`) so the user sees the inference.

use super::grounder::Grounder;
use super::model::{Bound, Resolution};
use super::referents::RefKind;
use super::spatial;
use super::typing::{fit, Fit};
use crate::diag::Code;
use crate::instr::ast::DraftStep;
use crate::vocab::{Param, Primitive};
use std::collections::BTreeSet;

impl Grounder<'_> {
    /// Fill the empty slot `pi` of `prim` from the scene by the rules above; `values` holds
    /// the referents of the step's other parameters. `None` after reporting why not.
    pub(super) fn fill(
        &mut self,
        step: &DraftStep,
        prim: &Primitive,
        pi: usize,
        values: &[Option<Vec<Bound>>],
    ) -> Option<Bound> {
        let g = self;
        let p = &prim.params[pi];
        if let Some(words) = &p.keyword {
            let d = g
                .rep
                .diag(
                    Code::TemplateNone,
                    format!("`{}` needs its {} to be said", prim.name, p.name),
                    &step.span,
                    "not said here",
                )
                .with_note(format!("`{}` is one of: {}", p.name, words.join(", ")));
            g.rep.push(d);
            return None;
        }
        if let Some((rel, reference)) = relation_slot(g, prim, pi, values) {
            return g.relation_region(step, prim, p, &rel, &reference);
        }
        let scene = g.scene();
        let own: BTreeSet<String> = values
            .iter()
            .flatten()
            .flatten()
            .flat_map(|b| {
                std::iter::once(b.name.clone())
                    .chain(scene.regions_of(&b.name).map(|r| r.name.clone()))
            })
            .collect();
        if let Some(b) = g.last_opened(step, prim, p, &own) {
            return Some(b);
        }
        g.only_fit(step, prim, p, &own)
    }

    /// 1. The region realising "<relation> <reference>".
    fn relation_region(
        &mut self,
        step: &DraftStep,
        prim: &Primitive,
        p: &Param,
        rel: &str,
        reference: &str,
    ) -> Option<Bound> {
        let g = self;
        let w = &g.world;
        match spatial::region_for(w, rel, reference) {
            Ok((region, why)) => {
                let d = g
                    .rep
                    .diag(
                        Code::TemplateFilled,
                        format!("the {} of `{}` is `{region}`", p.name, prim.name),
                        &step.span,
                        format!("{} {reference}", rel.replace('_', " ")),
                    )
                    .with_note(why.clone());
                g.rep.push(d);
                Some(Bound {
                    name: region,
                    span: None,
                    resolution: Resolution::SceneTemplate,
                    evidence: vec![why],
                })
            }
            Err(cands) if cands.len() > 1 => {
                let d = g
                    .rep
                    .diag(
                        Code::TemplateAmbiguous,
                        format!("several places are {} `{reference}`", rel.replace('_', " ")),
                        &step.span,
                        "which one?",
                    )
                    .with_note(format!("candidates: {}", cands.join(", ")));
                g.rep.push(d);
                None
            }
            Err(_) => {
                let d = g
                    .rep
                    .diag(
                        Code::TemplateNoRegion,
                        format!(
                            "no place of the scene is {} `{reference}`",
                            rel.replace('_', " ")
                        ),
                        &step.span,
                        "no such region",
                    )
                    .with_help(format!(
                        "declare a region {} it, e.g. `region {}_{}_region on TABLE ranges (...)`",
                        rel.replace('_', " "),
                        w.get(reference)
                            .map(|r| r.noun().replace(' ', "_"))
                            .unwrap_or_default(),
                        spatial_word(rel)
                    ));
                g.rep.push(d);
                None
            }
        }
    }

    /// 2. The last thing a step opened, if it fits the slot.
    fn last_opened(
        &mut self,
        step: &DraftStep,
        prim: &Primitive,
        p: &Param,
        own: &BTreeSet<String>,
    ) -> Option<Bound> {
        let g = self;
        let opened = g
            .disc
            .mentions
            .iter()
            .rev()
            .filter(|m| m.opened)
            .find_map(|m| g.fitted(&m.name, p).filter(|f| !own.contains(f)));
        if let Some(f) = opened {
            let label = g.world.label(&f);
            let d = g.rep.diag(
                Code::TemplateFilled,
                format!(
                    "`{}` does not say its {}: using {label}, opened before",
                    prim.name, p.name
                ),
                &step.span,
                format!("{} inferred here", p.name),
            );
            g.rep.push(d);
            Some(Bound {
                name: f,
                span: None,
                resolution: Resolution::SceneTemplate,
                evidence: vec!["the last thing opened".into()],
            })
        } else {
            None
        }
    }

    /// 3. The one thing of the scene that fits the slot, other than what the step names.
    fn only_fit(
        &mut self,
        step: &DraftStep,
        prim: &Primitive,
        p: &Param,
        own: &BTreeSet<String>,
    ) -> Option<Bound> {
        let g = self;
        let mut fits: Vec<String> = Vec::new();
        for r in g.world.refs {
            if r.kind == RefKind::TableRegion && !p.types.iter().any(|t| t == "Region") {
                continue;
            }
            if let Some(f) = g.fitted(&r.name, p) {
                if !own.contains(&f) && !fits.contains(&f) {
                    fits.push(f);
                }
            }
        }
        match fits.as_slice() {
            [one] => {
                let label = g.world.label(one);
                let d = g.rep.diag(
                    Code::TemplateFilled,
                    format!(
                        "`{}` does not say its {}: using {label}, the only {} in the scene",
                        prim.name,
                        p.name,
                        p.types.join(" or ")
                    ),
                    &step.span,
                    format!("{} inferred here", p.name),
                );
                g.rep.push(d);
                Some(Bound {
                    name: one.clone(),
                    span: None,
                    resolution: Resolution::SceneTemplate,
                    evidence: vec![format!("the only {} in the scene", p.types.join(" or "))],
                })
            }
            [] => {
                let d = g.rep.diag(
                    Code::TemplateNone,
                    format!(
                        "`{}` does not say its {}, and nothing in the scene is {}",
                        prim.name,
                        p.name,
                        p.types.join(" or ")
                    ),
                    &step.span,
                    "missing here",
                );
                g.rep.push(d);
                None
            }
            many => {
                let shown: Vec<String> = many.iter().take(8).map(|n| g.world.label(n)).collect();
                let more = if many.len() > 8 {
                    format!(" and {} more", many.len() - 8)
                } else {
                    String::new()
                };
                let d = g
                    .rep
                    .diag(
                        Code::TemplateAmbiguous,
                        format!(
                            "`{}` does not say its {}, and {} things could be meant",
                            prim.name,
                            p.name,
                            many.len()
                        ),
                        &step.span,
                        "say where",
                    )
                    .with_note(format!("candidates: {}{more}", shown.join(", ")))
                    .with_help(format!(
                        "name the {} (\"in the top drawer\"), or open it first",
                        p.name
                    ));
                g.rep.push(d);
                None
            }
        }
    }

    /// `n` itself, or its region, if that fits `p`.
    fn fitted(&self, n: &str, p: &Param) -> Option<String> {
        match fit(n, &p.types, &self.world) {
            Fit::Direct => Some(n.to_string()),
            Fit::Refined(r) => Some(r),
            _ => None,
        }
    }
}

/// The relation keyword and the reference of a step whose empty slot `pi` accepts a
/// `Region`: rule 1 applies.
fn relation_slot(
    g: &Grounder,
    prim: &Primitive,
    pi: usize,
    values: &[Option<Vec<Bound>>],
) -> Option<(String, String)> {
    let p = &prim.params[pi];
    let vocab = g.vocab();
    let accepts_region = p
        .types
        .iter()
        .any(|t| t == "Region" || vocab.is_subtype("Region", t));
    let relation = prim
        .params
        .iter()
        .zip(values)
        .find_map(|(q, v)| {
            (q.keyword.is_some())
                .then_some(v.as_ref())
                .flatten()
                .and_then(|bs| bs.first())
                .map(|b| b.name.clone())
        })
        .filter(|k| spatial::region_for_relation(k));
    let reference = prim
        .params
        .iter()
        .zip(values)
        .enumerate()
        .filter(|(i, (q, _))| *i != 0 && *i != pi && q.keyword.is_none())
        .find_map(|(_, (_, v))| v.as_ref().and_then(|bs| bs.first()).map(|b| b.name.clone()));
    match (accepts_region, relation, reference) {
        (true, Some(rel), Some(reference)) => Some((rel, reference)),
        _ => None,
    }
}

fn spatial_word(rel: &str) -> &'static str {
    match rel {
        "left_of" => "left",
        "right_of" => "right",
        "front_of" => "front",
        "behind" => "back",
        _ => "next_to",
    }
}
