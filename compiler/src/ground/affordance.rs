//! Affordance types of scene names ([`types_of`]) and whether types fit a slot
//! ([`satisfies`]). Pure functions of the scene and the vocabulary.
//!
//! - an entity: its category's types (an unknown category: `Graspable` for objects,
//!   `Fixture` for fixtures);
//! - a sub-region its owner's category declares: the region's declared types;
//! - a region with ranges (a place on a table): `Region`, `Surface` (primitives.md lists
//!   table regions as surfaces);
//! - any other region: `Region`;
//!
//! then their supertypes, breadth first, each once.

use super::decls::DeclTable;
use crate::scene::{EntityKind, Scene};
use crate::vocab::Vocabulary;
use std::sync::Arc;

/// An object of a category stdlib does not know is assumed graspable; a fixture, a fixture.
pub const UNKNOWN_OBJECT_TYPES: [&str; 1] = ["Graspable"];
pub const UNKNOWN_FIXTURE_TYPES: [&str; 1] = ["Fixture"];
/// Regions with ranges (places on a table) are regions things can be put on.
pub const PLACE_TYPES: [&str; 2] = ["Region", "Surface"];
/// A sub-region the category does not declare is only known to be a region.
pub const UNDECLARED_REGION_TYPES: [&str; 1] = ["Region"];

/// The affordance types of an entity or region of `scene`, declared types first, then
/// their supertypes (transitively, each once). Empty if `name` is not in the scene.
///
/// - an entity: its category's types (an unknown category: `Graspable` for objects,
///   `Fixture` for fixtures);
/// - a sub-region its owner's category declares: the region's declared types;
/// - a region with ranges (a place on a table): `Region`, `Surface`;
/// - any other region: `Region`.
pub fn types_of(name: &str, scene: &Scene, vocab: &Vocabulary) -> Vec<String> {
    let declared: Vec<String> = if let Some(e) = scene.entity(name) {
        match vocab.category(&e.category) {
            Some(c) => c.types.clone(),
            None => match e.kind {
                EntityKind::Object => UNKNOWN_OBJECT_TYPES.iter().map(|s| s.to_string()).collect(),
                EntityKind::Fixture => UNKNOWN_FIXTURE_TYPES
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
            },
        }
    } else if let Some(r) = scene.region(name) {
        let decl = scene
            .entity(&r.target)
            .and_then(|e| vocab.category(&e.category))
            .and_then(|c| c.region(&r.local));
        match decl {
            Some(d) => d.types.clone(),
            None if !r.ranges.is_empty() => PLACE_TYPES.iter().map(|s| s.to_string()).collect(),
            None => UNDECLARED_REGION_TYPES
                .iter()
                .map(|s| s.to_string())
                .collect(),
        }
    } else {
        return Vec::new();
    };
    with_supertypes(declared, vocab)
}

/// [`types_of`] of every category and declared region of a vocabulary, supertypes
/// included, computed once per vocabulary and shared (preparing a scene then copies no
/// type list); [`TypeTable::types_of`] equals [`types_of`].
#[derive(Clone, Debug, Default)]
pub struct TypeTable {
    declared: DeclTable<Arc<[String]>>,
    unknown_object: Arc<[String]>,
    unknown_fixture: Arc<[String]>,
    place: Arc<[String]>,
    undeclared_region: Arc<[String]>,
}

impl TypeTable {
    pub fn of(vocab: &Vocabulary) -> Self {
        let closed =
            |types: &[String]| -> Arc<[String]> { with_supertypes(types.to_vec(), vocab).into() };
        let fixed =
            |types: &[&str]| closed(&types.iter().map(|t| t.to_string()).collect::<Vec<_>>());
        TypeTable {
            declared: DeclTable::of(vocab, |c| closed(&c.types), |r| closed(&r.types)),
            unknown_object: fixed(&UNKNOWN_OBJECT_TYPES),
            unknown_fixture: fixed(&UNKNOWN_FIXTURE_TYPES),
            place: fixed(&PLACE_TYPES),
            undeclared_region: fixed(&UNDECLARED_REGION_TYPES),
        }
    }

    /// [`types_of`] `name` in `scene`, for the vocabulary the table was built from.
    pub fn types_of(&self, name: &str, scene: &Scene) -> Arc<[String]> {
        if let Some(e) = scene.entity(name) {
            match self.declared.category(&e.category) {
                Some(types) => types.clone(),
                None => match e.kind {
                    EntityKind::Object => self.unknown_object.clone(),
                    EntityKind::Fixture => self.unknown_fixture.clone(),
                },
            }
        } else if let Some(r) = scene.region(name) {
            let declared = scene
                .entity(&r.target)
                .and_then(|e| self.declared.region(&e.category, &r.local));
            match declared {
                Some(types) => types.clone(),
                None if !r.ranges.is_empty() => self.place.clone(),
                None => self.undeclared_region.clone(),
            }
        } else {
            Arc::from(Vec::new())
        }
    }
}

/// `types` followed by all their supertypes, breadth first, without repeats.
pub fn with_supertypes(types: Vec<String>, vocab: &Vocabulary) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut queue: std::collections::VecDeque<String> = types.into_iter().collect();
    while let Some(t) = queue.pop_front() {
        if out.contains(&t) {
            continue;
        }
        if let Some(d) = vocab.type_decl(&t) {
            queue.extend(d.supertypes.iter().cloned());
        }
        out.push(t);
    }
    out
}

/// True if a thing with `have` types may fill a slot that accepts any of `want`
/// (an empty `want` accepts anything).
pub fn satisfies(have: &[String], want: &[String], vocab: &Vocabulary) -> bool {
    want.is_empty()
        || have
            .iter()
            .any(|h| want.iter().any(|w| h == w || vocab.is_subtype(h, w)))
}

#[cfg(test)]
mod table_tests {
    use super::*;
    use crate::scene::{Entity, EntityKind};

    /// The table computed once per vocabulary gives what `types_of` computes per name:
    /// for every entity and region of every stdlib scene, an entity of an unknown
    /// category, and a name the scene does not have.
    #[test]
    fn the_type_table_answers_as_types_of_does() {
        let std = crate::stdlib::get();
        let table = TypeTable::of(&std.vocab);
        for scene in &std.scenes {
            let mut scene = scene.clone();
            scene.objects.push(Entity {
                name: "gizmo_1".into(),
                category: "gizmo".into(),
                kind: EntityKind::Object,
                span: None,
            });
            let names: Vec<String> = scene
                .entities()
                .map(|e| e.name.clone())
                .chain(scene.regions.iter().map(|r| r.name.clone()))
                .chain(["no_such_thing".to_string()])
                .collect();
            for n in names {
                assert_eq!(
                    &table.types_of(&n, &scene)[..],
                    &types_of(&n, &scene, &std.vocab)[..],
                    "{n}"
                );
            }
        }
    }
}
