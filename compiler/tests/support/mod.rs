pub mod spans;
pub mod steps;
