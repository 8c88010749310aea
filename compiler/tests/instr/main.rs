//! Tests of the instruction language (`nsvla_compiler::instr`): fixture snapshots of every
//! construct, the 40 LIBERO instructions, paraphrase equivalence and properties.

mod diagnostics;
mod fixtures;
mod libero;
mod paraphrase;
mod props;
mod render;
