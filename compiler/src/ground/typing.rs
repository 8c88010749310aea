//! Fitting a name to a parameter's types: directly, by refining a whole entity to its
//! default region ("in the basket" is the basket's `contain_region`; "on the stove" its
//! `cook_region`), or to its only fitting region, or by lifting a region to its owner
//! ("close it" after putting a mug in the microwave's `heating_region` closes the
//! microwave). Several fitting regions and no default is ambiguous (`E0201`, "which
//! compartment of the caddy?"). A control stands for the one device of the scene that its
//! category `drives` ("press the button" acts on the lamp); several such devices are
//! ambiguous too.

use super::affordance::satisfies;
use super::referents::World;
use crate::scene::Region;

/// How a name fits a slot.
#[derive(Clone, Debug, PartialEq)]
pub enum Fit {
    /// It has a fitting type itself.
    Direct,
    /// The whole entity was named; this region of it has the type (its `default`, or the
    /// only region of the scene that fits).
    Refined(String),
    /// Several of the entity's regions fit and none is the default.
    RefineAmbiguous(Vec<String>),
    /// A region was named; its owner has the type.
    Lifted(String),
    /// A control was named ("the button"); the one device of the scene it drives (its
    /// category's `drives`) has the type.
    Driven(String),
    /// A control was named and several devices of the scene it drives fit.
    DrivenAmbiguous(Vec<String>),
    /// Nothing fits.
    No,
}

/// Fit `name` to a slot accepting `want`.
pub fn fit(name: &str, want: &[String], w: &World) -> Fit {
    let (scene, vocab) = (w.scene, w.vocab);
    if satisfies(&w.types_of(name), want, vocab) {
        return Fit::Direct;
    }
    if let Some(e) = scene.entity(name) {
        if let Some(c) = vocab.category(&e.category).filter(|c| !c.drives.is_empty()) {
            let devices: Vec<String> = scene
                .entities()
                .filter(|d| c.drives.contains(&d.category))
                .filter(|d| satisfies(&w.types_of(&d.name), want, vocab))
                .map(|d| d.name.clone())
                .collect();
            match devices.as_slice() {
                [] => {}
                [one] => return Fit::Driven(one.clone()),
                _ => return Fit::DrivenAmbiguous(devices),
            }
        }
        let fitting: Vec<&Region> = scene
            .regions_of(&e.name)
            .filter(|r| satisfies(&w.types_of(&r.name), want, vocab))
            .collect();
        let cat = vocab.category(&e.category);
        let default: Vec<&&Region> = fitting
            .iter()
            .filter(|r| {
                cat.and_then(|c| c.region(&r.local)).is_some_and(|d| {
                    d.default_for
                        .iter()
                        .any(|t| want.iter().any(|w| t == w || vocab.is_subtype(t, w)))
                })
            })
            .collect();
        return match (default.as_slice(), fitting.as_slice()) {
            ([one], _) => Fit::Refined(one.name.clone()),
            ([], [one]) => Fit::Refined(one.name.clone()),
            ([], []) => Fit::No,
            (_, many) => Fit::RefineAmbiguous(many.iter().map(|r| r.name.clone()).collect()),
        };
    }
    if let Some(r) = scene.region(name) {
        if scene.entity(&r.target).is_some() && satisfies(&w.types_of(&r.target), want, vocab) {
            return Fit::Lifted(r.target.clone());
        }
    }
    Fit::No
}
