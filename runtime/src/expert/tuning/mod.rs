//! The expert's tuning: every number its skills decide by, named, with its unit and, where
//! the history (git log, ARCHITECTURE.md) says, why it has that value. Grouped by the skill
//! that uses it; a skill file imports its own group.
//!
//! Units: lengths in metres, angles in radians, speeds in metres per second (the servo's
//! cap, [`crate::expert::skills::motion::servo`]), durations in control steps (20 Hz),
//! finger openings in metres (the distance between the fingers, as observed), gripper
//! commands in LIBERO's [-1, 1] (+1 closes).
//!
//! Every value is the one the expert was tuned with on the 40 LIBERO development tasks
//! (`nsvlac bench expert --seeds 10`: 394/400 episodes); moving one changes that table.
//! Trivial factors (0, 1, 2, a half) stay inline where they are used.

pub mod articulate;
pub mod grasp;
pub mod motion;
pub mod pick;
pub mod place;
pub mod push;
