//! nsvla's runtime: interprets the plan IR on a simulated tabletop with an articulated arm.
//!
//! - [`obs`]: observations and actions (the interface between the world and controllers);
//! - [`control`]: the [`control::Controller`] trait every policy implements (the scripted
//!   expert, the learned neuro-symbolic policy, ablations);
//! - [`demo`]: recorded demonstrations and their on-disk format;
//! - [`policy`]: the learned neuro-symbolic policy (frozen encoder, pointer classifier,
//!   chunked solver, checkpoints, the learned [`control::Controller`]);
//! - [`train`]: behaviour cloning and classifier supervision from demonstrations;
//! - [`sim`]: the rapier world built from a scene (arena, fixtures, objects, the arm),
//!   stepped by 7-D actions; [`catalog`] (stdlib/objects.json), [`kinematics`] (Panda
//!   DH, Jacobian, IK), [`geometry`] (sites and regions as boxes);
//! - [`predicates`]: LIBERO's goal predicates evaluated geometrically;
//! - [`expert`]: the scripted expert, one phase machine per primitive;
//! - [`episode`]: the episode loop with per-primitive status and PSCR;
//! - [`render`]: ray-cast images and contact sheets; [`tasks`]: compiled task files.
//!
//! Dependency direction: the runtime depends on `nsvla-compiler` (scene model, plan IR),
//! never the reverse.

pub mod catalog;
pub mod control;
pub mod demo;
pub mod episode;
pub mod eval;
pub mod expert;
pub mod geometry;
pub mod kinematics;
pub mod obs;
pub mod policy;
pub mod predicates;
pub mod record;
pub mod render;
pub mod sim;
pub mod tasks;
pub mod train;
