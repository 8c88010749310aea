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
//!   (:init (Pred arg ...) ...)             ; LIBERO's predicates, and (Holding obj)
//!   (:goal (And (Pred arg ...) ...)))      ; or a single atom
//! ```
//!
//! A region's full name is `<target>_<name>`. Problems get `E06xx` errors / `W06xx`
//! warnings with spans; the importer keeps everything it understood. As LIBERO's loader
//! does, init atoms that name undeclared things are dropped with a warning; in the goal
//! they are errors. The returned scene keeps the invariant of [`crate::scene`]: unique
//! names, atoms over declared names only.
//!
//! Files: `importer` (the state and what the steps share), `problem` (the walk over the
//! sections), `regions`, `entities` (entities and atoms).
//!
//! # LIBERO quirks the importer and grounding meet
//!
//! - All ten `libero_goal` files declare `right_region`/`left_region` with `:target
//!   bowl_drainer_1`, which is declared nowhere: `W0603`, the regions are dropped (LIBERO
//!   builds no site for them either). The same files give two regions the local name
//!   `top_region` (of `wooden_cabinet_1` and of `wine_rack_1`): the full names differ.
//! - `KITCHEN_SCENE8_put_both_moka_pots_on_the_stove`: the goal also demands
//!   `Turnon(flat_stove_1)`, which the instruction never says; the init already has it, so
//!   a plan that only places the pots reaches the goal.
//! - `KITCHEN_SCENE6`: the microwave starts `Open`; "put the mug in the microwave and close
//!   it" closes the microwave (`Close(microwave_1)`), not its `heating_region`.
//! - `put_the_cream_cheese_in_the_bowl.bddl` says "Put the cream cheese **on** the bowl" and
//!   its goal is `On(cream_cheese_1, akita_black_bowl_1)`: the bowl is a Surface there.
//! - `libero_goal` calls the cabinet "the drawer": "the top layer of the drawer" is
//!   `wooden_cabinet_1_top_region`, "the top of the drawer" (files named
//!   `..._on_top_of_the_cabinet`) is `wooden_cabinet_1_top_side`. File names and
//!   `(:language)` differ in many tasks ("black bowl" / "akita black bowl", "cookie box" /
//!   "cookies box", "top drawer" / "top layer"): grounding works from `(:language)`.
//! - Region names carry meaning the atoms do not: `next_to_box_region` is next to the
//!   cookies because the cookies start in `box_region`; `between_plate_ramekin_region`,
//!   `plate_left_region`, `stove_front_region`, `table_center`. `:obj_of_interest` may list
//!   a region (`main_table_stove_front_region`).
//! - Decimals such as `0.27499999999999997` and `-0.010000000000000002` are common;
//!   `KITCHEN_SCENE4` uses `white_cabinet`, the others `wooden_cabinet` (same asset).

mod entities;
mod importer;
mod problem;
mod regions;

pub use importer::{INIT_PREDICATES, PREDICATES, SECTIONS};

use super::model::{Scene, SceneOrigin};
use super::sexpr;
use crate::diag::{Diagnostic, SourceId, Sources};
use importer::Importer;

/// Import a BDDL task file. `id` becomes [`Scene::id`] (conventionally the file stem).
/// Never panics; the scene holds everything that could be understood.
pub fn import(text: &str, source: SourceId, id: &str) -> (Scene, Vec<Diagnostic>) {
    let mut imp = Importer::new(text, source, id);
    let (exprs, diags) = sexpr::read(text, source, &SECTIONS, 2);
    imp.diags.extend(diags);
    imp.run(&exprs);
    (imp.scene, imp.diags)
}

/// Read and import a `.bddl` file, registering its text in `sources`. The scene's id is the
/// file stem and its origin the path. `None` only if the file cannot be read (`E0001`).
pub fn load(path: &std::path::Path, sources: &mut Sources) -> (Option<Scene>, Vec<Diagnostic>) {
    let text = match crate::diag::input::read_source(path) {
        Ok(t) => t,
        Err(d) => return (None, vec![d]),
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
