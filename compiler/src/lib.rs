//! nsvla's compiler: natural-language instructions and `.nsv` files to verified plans.
//!
//! Data flows one way:
//! text -> tokens ([`instr`]) -> syntax -> draft steps -> grounded steps ([`ground`])
//! -> checked plan ([`check`]) -> plan IR ([`ir`]).
//! [`scene`] and [`vocab`] are the inputs every phase reads; [`diag`] is how every phase
//! reports. [`nsv`] is the project's own language, in which stdlib is written; [`nsvtest`]
//! runs the plan checks and unit tests of `.nsv` files through the [`driver`].

pub mod check;
pub mod devset;
pub mod diag;
pub mod driver;
pub mod ground;
pub mod instr;
pub mod ir;
pub mod nsv;
pub mod nsvtest;
pub mod scene;
pub mod semantic;
pub mod stdlib;
pub mod vocab;
