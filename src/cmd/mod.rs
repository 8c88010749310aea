//! One module per sub-command. Each parses nothing itself (clap does) and returns an
//! [`Exit`] code; printing goes through the renderers of `nsvla_compiler::diag`.

pub mod check;
pub mod compile;
pub mod explain;
pub mod fmt;
pub mod lsp;

use std::process::ExitCode;

/// The documented exit codes of `nsvlac`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    Ok = 0,
    InputErrors = 1,
    Usage = 2,
    Internal = 101,
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> ExitCode {
        ExitCode::from(e as u8)
    }
}

/// Output format shared by the sub-commands that report diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum Format {
    #[default]
    Text,
    Json,
}
