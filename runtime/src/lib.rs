//! nsvla's runtime: interprets the plan IR on a simulated tabletop with an articulated arm.
//!
//! Layers, each a folder; a layer uses only the layers above it in this list:
//! - [`obs`] and [`control`]: the interface between the world and its controllers
//!   (observations, 7-D actions, the [`control::Controller`] trait);
//! - [`sim`]: the rapier world built from a scene (arena, fixtures, objects, the arm),
//!   stepped by 7-D actions, with the object catalog (stdlib/objects.json), the arm's
//!   kinematics, sites and regions as boxes, LIBERO's goal predicates evaluated
//!   geometrically, and ray-cast rendering;
//! - [`expert`]: the scripted expert, one phase machine per primitive;
//! - [`policy`]: the learned neuro-symbolic policy (frozen encoder, pointer classifier,
//!   chunked solver, checkpoints, the learned controller);
//! - [`run`]: the episode loop with per-primitive status and PSCR, and task files
//!   compiled into plans (the one suite loader);
//! - [`learn`]: demonstrations and their on-disk format, recording, behaviour cloning,
//!   evaluation.
//!
//! [`files`] is how every layer writes files (atomically, with diagnostics).
//!
//! Dependency direction: the runtime depends on `nsvla-compiler` (scene model, plan IR),
//! never the reverse.

pub mod control;
pub mod expert;
pub mod files;
pub mod learn;
pub mod obs;
pub mod policy;
pub mod run;
pub mod sim;
