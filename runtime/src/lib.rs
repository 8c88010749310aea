//! nsvla's runtime: interprets the plan IR on a simulated tabletop with an articulated arm.
//!
//! - [`obs`]: observations and actions (the interface between the world and controllers);
//! - [`control`]: the [`control::Controller`] trait every policy implements (the scripted
//!   expert, the learned neuro-symbolic policy, ablations);
//! - [`demo`]: recorded demonstrations and their on-disk format;
//! - [`policy`]: the learned neuro-symbolic policy (frozen encoder, pointer classifier,
//!   chunked solver, checkpoints, the learned [`control::Controller`]);
//! - [`train`]: behaviour cloning and classifier supervision from demonstrations.
//!
//! Dependency direction: the runtime depends on `nsvla-compiler` (scene model, plan IR),
//! never the reverse.

pub mod control;
pub mod demo;
pub mod obs;
pub mod catalog;
pub mod kinematics;
pub mod geometry;
pub mod sim;
pub mod render;
pub mod episode;
pub mod expert;
pub mod predicates;
pub mod goalplan;
pub mod eval;
pub mod policy;
pub mod train;
