//! Learning from demonstrations: the dataset format ([`demo`]), recording episodes as
//! demonstrations ([`record`]), behaviour cloning of the policy ([`train`]) and
//! evaluation of a controller over a suite of task files ([`eval`]).

pub mod demo;
pub mod eval;
pub mod finetune;
pub mod progress;
pub mod record;
pub mod train;
