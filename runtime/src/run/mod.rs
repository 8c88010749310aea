//! Running plans: the episode loop ([`episode`]) that drives any controller through a
//! compiled plan with per-primitive status and PSCR, and task files compiled into plans
//! ([`tasks`]).

pub mod episode;
pub mod tasks;
