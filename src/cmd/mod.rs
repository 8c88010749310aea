//! One module per sub-command. Each parses nothing itself (clap does) and returns an
//! [`Exit`] code; printing goes through the renderers of `nsvla_compiler::diag`.

pub mod bench;
pub mod check;
pub mod compile;
pub mod demos;
pub mod eval;
pub mod explain;
pub mod fmt;
pub mod run;
pub mod devset;
pub mod lsp;
pub mod train;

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

use nsvla_compiler::diag::{self, render, Code, Diagnostic, Sources};
use nsvla_compiler::driver::Session;
use nsvla_compiler::scene::Scene;
use std::io::IsTerminal;

/// The exit code for a set of diagnostics: I/O and usage problems are 2, other errors 1.
pub fn exit_for(diags: &[Diagnostic]) -> Exit {
    let errors: Vec<&Diagnostic> = diags.iter().filter(|d| d.is_error()).collect();
    if errors
        .iter()
        .any(|d| matches!(d.code, Code::IoRead | Code::IoWrite | Code::Usage))
    {
        Exit::Usage
    } else if errors.iter().any(|d| d.code == Code::Internal) {
        Exit::Internal
    } else if !errors.is_empty() {
        Exit::InputErrors
    } else {
        Exit::Ok
    }
}

/// Render diagnostics as text on stderr (coloured on a terminal).
pub fn eprint_diagnostics(diags: &[Diagnostic], sources: &Sources) {
    if diags.is_empty() {
        return;
    }
    let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    eprint!(
        "{}",
        render::to_text(diags, sources, render::TextOptions { color })
    );
}

/// The scene named by `--scene`, or the default scene. On failure the diagnostics are
/// printed in `format` and the exit code returned.
pub fn load_scene(
    session: &mut Session,
    path: Option<&std::path::Path>,
    format: Format,
) -> Result<Scene, Exit> {
    let Some(path) = path else {
        return Ok(session.default_scene());
    };
    let (scene, diags) = session.load_scene(path);
    match scene {
        Some(s) if !diag::has_errors(&diags) => {
            if format == Format::Text {
                eprint_diagnostics(&diags, &session.sources);
            }
            Ok(s)
        }
        _ => {
            match format {
                Format::Text => eprint_diagnostics(&diags, &session.sources),
                Format::Json => println!(
                    "{}",
                    serde_json::to_string_pretty(&serde_json::json!({"plan": null, "diagnostics": render::to_json(&diags, &session.sources)}))
                        .unwrap_or_default()
                ),
            }
            Err(exit_for(&diags).max_severity())
        }
    }
}

impl Exit {
    /// A failure exit, never `Ok` (used when a phase failed without its own error code).
    fn max_severity(self) -> Exit {
        if self == Exit::Ok {
            Exit::InputErrors
        } else {
            self
        }
    }
}
