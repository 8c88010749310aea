//! The discourse: what earlier steps of the instruction talked about, and the pronouns that
//! refer back to it.
//!
//! - "it" is the object of the last step if it fits the slot, else the latest mention that
//!   fits (so "close it" after "put the mug in the microwave" reaches the microwave by
//!   lifting its `heating_region`); never another argument of the same step.
//! - "them" is the last group ("both moka pots"), except right after a step that stacked one
//!   object on another ("stack the left bowl on the right bowl and place them in the
//!   tray"): then "them" is the stack, carried by its base (the right bowl, with the left
//!   one on it).
//! - After a step whose object failed, a pronoun is not guessed (the error is already
//!   reported).
//! - Things a relative names on its own ("the bowl in the top drawer") are mentions too, and
//!   "opened" (the last thing opened fills an empty `container`, see `template`) means a
//!   step whose primitive has the effect `Open(param)`.

use super::candidates::Matched;
use super::model::{Bound, Resolution};
use super::referents::World;
use super::reporter::Reporter;
use super::typing::{fit, Fit};
use crate::diag::Code;
use crate::instr::ast::{NounPhrase, Quantifier, Word};
use crate::scene::{EntityKind, Scene};
use crate::vocab::{Primitive, Term};
use std::collections::BTreeSet;

#[derive(Clone, Debug)]
pub(super) struct Mention {
    pub(super) name: String,
    /// A step made it open (it is "the last opened container").
    pub(super) opened: bool,
}

/// What earlier steps talked about.
#[derive(Clone, Debug, Default)]
pub(super) struct Discourse {
    pub(super) mentions: Vec<Mention>,
    /// The objects acted on by the last step (its first parameter).
    pub(super) last_object: Vec<String>,
    /// The last group of several things ("both moka pots").
    pub(super) last_plural: Option<Vec<String>>,
    /// The stack the last step made, `(top, base)`: it put one movable object on another
    /// ("stack the left bowl on the right bowl"). "them" after it is the stack, which is
    /// moved by moving its base ("... and place them in the tray").
    pub(super) last_stack: Option<(String, String)>,
    /// The last step's object could not be grounded: a pronoun after it is not guessed
    /// (its error was already reported).
    pub(super) last_failed: bool,
}

impl Discourse {
    /// Record a step's referents (`values`, parallel to `prim.params`; `None` where the
    /// argument failed), after the things its relatives named (`relatives`).
    pub(super) fn remember(
        &mut self,
        prim: &Primitive,
        values: &[Option<Vec<Bound>>],
        relatives: Vec<String>,
        scene: &Scene,
    ) {
        for name in relatives {
            self.mentions.push(Mention {
                name,
                opened: false,
            });
        }
        let mut first_object = true;
        for (pi, p) in prim.params.iter().enumerate() {
            if p.keyword.is_some() {
                continue;
            }
            let Some(bs) = &values[pi] else {
                if first_object {
                    self.last_object.clear();
                    self.last_failed = true;
                }
                first_object = false;
                continue;
            };
            let opened = prim
                .effects
                .iter()
                .any(|l| !l.negated && l.pred == "Open" && l.args == [Term::Param(p.name.clone())]);
            for b in bs {
                self.mentions.push(Mention {
                    name: b.name.clone(),
                    opened,
                });
            }
            if first_object {
                self.last_object = bs.iter().map(|b| b.name.clone()).collect();
                self.last_failed = false;
                first_object = false;
            }
            if bs.len() > 1 {
                self.last_plural = Some(bs.iter().map(|b| b.name.clone()).collect());
            }
        }
        self.last_stack = stack_made(prim, values, scene);
    }

    /// Resolve a pronoun for a slot accepting `want`; `exclude` are the names the step's
    /// earlier arguments are bound to.
    pub(super) fn pronoun(
        &self,
        word: &Word,
        plural: bool,
        want: &[String],
        exclude: &[String],
        world: &World,
        rep: &mut Reporter,
    ) -> Result<Vec<Bound>, ()> {
        if plural {
            return self.them(word, rep);
        }
        if self.last_failed {
            // What "it" means was not grounded: its error is already reported.
            return Err(());
        }
        let fits = |n: &str| !exclude.iter().any(|e| e == n) && fit(n, want, world) != Fit::No;
        let pick = self
            .last_object
            .last()
            .filter(|n| fits(n))
            .map(|n| (n.clone(), "the last thing acted on".to_string()))
            .or_else(|| {
                self.mentions.iter().rev().find(|m| fits(&m.name)).map(|m| {
                    let t = if want.is_empty() {
                        "".to_string()
                    } else {
                        format!(" that is {}", want.join(" or "))
                    };
                    (m.name.clone(), format!("the last thing mentioned{t}"))
                })
            });
        if let Some((n, why)) = pick {
            return Ok(vec![Bound {
                name: n,
                span: Some(word.span.clone()),
                resolution: Resolution::Discourse,
                evidence: vec![format!("`{}` = {why}", word.text)],
            }]);
        }
        let mut d = rep.diag(
            Code::GroundNoAntecedent,
            format!("`{}` has nothing to refer to", word.text),
            &word.span,
            if self.mentions.is_empty() {
                "nothing was mentioned before".to_string()
            } else {
                format!("nothing mentioned before is {}", want.join(" or "))
            },
        );
        if !self.mentions.is_empty() {
            let named: Vec<String> = self
                .mentions
                .iter()
                .map(|m| format!("`{}`", m.name))
                .collect::<BTreeSet<_>>()
                .into_iter()
                .collect();
            d = d.with_note(format!("mentioned before: {}", named.join(", ")));
        }
        d = d.with_help("name the thing instead of using a pronoun");
        rep.push(d);
        Err(())
    }

    /// "them": the stack just made, else the last group.
    fn them(&self, word: &Word, rep: &mut Reporter) -> Result<Vec<Bound>, ()> {
        if let Some((top, base)) = self.last_stack.clone() {
            return Ok(vec![Bound {
                name: base.clone(),
                span: Some(word.span.clone()),
                resolution: Resolution::Discourse,
                evidence: vec![format!(
                    "`{}` = the stack just made (`{top}` on `{base}`), carried by its base",
                    word.text
                )],
            }]);
        }
        if let Some(group) = self.last_plural.clone() {
            return Ok(group
                .into_iter()
                .map(|n| Bound {
                    name: n,
                    span: Some(word.span.clone()),
                    resolution: Resolution::Discourse,
                    evidence: vec![format!(
                        "`{}` = the things named together before",
                        word.text
                    )],
                })
                .collect());
        }
        let d = rep
            .diag(
                Code::GroundNoAntecedent,
                format!("`{}` has nothing to refer to", word.text),
                &word.span,
                "no group of things was named before",
            )
            .with_help("name the things, e.g. \"both moka pots\"");
        rep.push(d);
        Err(())
    }
}

/// `(top, base)` if the step puts one movable object on another: an effect `On(a, b)` with
/// each parameter bound to a single object of the scene.
fn stack_made(
    prim: &Primitive,
    values: &[Option<Vec<Bound>>],
    scene: &Scene,
) -> Option<(String, String)> {
    let single = |param: &str| {
        let pi = prim.params.iter().position(|p| p.name == param)?;
        match values.get(pi)?.as_deref()? {
            [b] => scene
                .entity(&b.name)
                .filter(|e| e.kind == EntityKind::Object)
                .map(|e| e.name.clone()),
            _ => None,
        }
    };
    prim.effects
        .iter()
        .find_map(|l| match (l.negated, l.pred.as_str(), l.args.as_slice()) {
            (false, "On", [Term::Param(a), Term::Param(b)]) => Some((single(a)?, single(b)?)),
            _ => None,
        })
}

/// The candidate sets a relative's noun phrase names: one set per conjunct ("between the
/// plate and the ramekin" gives two). A pronoun in a relative refers back like "it"/"them",
/// without the slot's types.
pub(super) fn rel_sets<'a>(
    w: &World<'a>,
    np: &NounPhrase,
    rep: &mut Reporter,
    disc: &Discourse,
) -> Result<Vec<Vec<String>>, ()> {
    match np {
        NounPhrase::Pronoun { word, plural } => {
            let group: Vec<String> = if *plural {
                disc.last_plural.clone().unwrap_or_default()
            } else {
                disc.last_object
                    .last()
                    .cloned()
                    .or_else(|| disc.mentions.last().map(|m| m.name.clone()))
                    .into_iter()
                    .collect()
            };
            if group.is_empty() {
                let d = rep.diag(
                    Code::GroundNoAntecedent,
                    format!("`{}` has nothing to refer to", word.text),
                    &word.span,
                    "nothing was mentioned before",
                );
                rep.push(d);
                return Err(());
            }
            Ok(if *plural {
                group.into_iter().map(|g| vec![g]).collect()
            } else {
                vec![group]
            })
        }
        NounPhrase::Description(d) => {
            let m: Matched =
                w.match_description(d, rep, &mut |w2, np2, rep2| rel_sets(w2, np2, rep2, disc))?;
            let names: Vec<String> = m.cands.iter().map(|c| w.refs[c.idx].name.clone()).collect();
            if d.plural || matches!(d.quantifier, Some(Quantifier::Both | Quantifier::Count(_))) {
                // "between the plates": one set per thing.
                Ok(names.into_iter().map(|n| vec![n]).collect())
            } else {
                Ok(vec![names])
            }
        }
        NounPhrase::Conjunction { items, .. } => {
            let mut out = Vec::new();
            for it in items {
                out.extend(rel_sets(w, it, rep, disc)?);
            }
            Ok(out)
        }
    }
}
