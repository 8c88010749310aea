//! One module per sub-command. Each parses nothing itself (clap does) and returns an
//! [`Exit`] code; printing goes through the renderers of `nsvla_compiler::diag`.

pub mod bench;
pub mod bench_compile;
pub mod check;
pub mod check_nsv;
pub mod compile;
pub mod compile_batch;
pub mod demos;
pub mod devset;
pub mod eval;
pub mod explain;
pub mod finetune;
pub mod fmt;
pub mod lsp;
pub mod run;
pub mod semantic;
pub mod test;
pub mod train;

use std::process::ExitCode;

/// The documented exit codes of `nsvlac`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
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

/// Print the outcome of `compile` or `check --plan` and return its exit code.
///
/// A JSON document on stdout, pretty-printed (the `--format json` output of every
/// sub-command).
pub fn print_json(v: &impl serde::Serialize) {
    println!("{}", serde_json::to_string_pretty(v).unwrap_or_default());
}

/// Text: the plan on stdout, diagnostics on stderr. JSON: on success the plan IR document on
/// stdout and, when there are warnings or notes, their JSON array on stderr; on failure
/// `{"plan": null, "diagnostics": [...]}` on stdout, so a caller always parses stdout.
pub fn emit_compilation(
    out: &nsvla_compiler::driver::Compilation,
    sources: &Sources,
    format: Format,
) -> Exit {
    match format {
        Format::Json => match &out.plan {
            Some(plan) => {
                print_json(plan);
                if !out.diagnostics.is_empty() {
                    let diagnostics = render::to_json(&out.diagnostics, sources);
                    eprintln!(
                        "{}",
                        serde_json::to_string_pretty(&diagnostics).unwrap_or_default()
                    );
                }
            }
            None => print_failure(&out.diagnostics, sources, format),
        },
        Format::Text => {
            if let Some(plan) = &out.plan {
                print!("{}", nsvla_compiler::ir::text::plan_text(plan));
            }
            eprint_diagnostics(&out.diagnostics, sources);
        }
    }
    // A plan is only emitted without errors; a missing plan is always a failure.
    match exit_for(&out.diagnostics) {
        Exit::Ok if out.plan.is_none() => Exit::InputErrors,
        e => e,
    }
}

/// Report a run that produced no plan: text diagnostics on stderr, or
/// `{"plan": null, "diagnostics": [...]}` on stdout.
pub fn print_failure(diags: &[Diagnostic], sources: &Sources, format: Format) {
    match format {
        Format::Text => eprint_diagnostics(diags, sources),
        Format::Json => print_json(
            &serde_json::json!({"plan": null, "diagnostics": render::to_json(diags, sources)}),
        ),
    }
}

/// Report the diagnostic that ends a command in `format` (as [`print_failure`] does) and
/// return its exit code.
pub fn fail_in(d: Diagnostic, sources: &Sources, format: Format) -> Exit {
    print_failure(std::slice::from_ref(&d), sources, format);
    exit_for(&[d])
}

/// [`fail_in`] for a diagnostic outside any source file, as text on stderr.
pub fn fail(d: Diagnostic) -> Exit {
    fail_in(d, &Sources::new(), Format::Text)
}

/// Read a file, or standard input for `-`.
/// Not UTF-8 is `E0004` (exit 1); a leading byte-order mark is dropped.
pub fn read_input(path: &std::path::Path) -> Result<String, Diagnostic> {
    if path.as_os_str() != "-" {
        return diag::input::read_source(path);
    }
    let mut bytes = Vec::new();
    match std::io::Read::read_to_end(&mut std::io::stdin(), &mut bytes) {
        Ok(_) => diag::input::decode_source(bytes, "<stdin>"),
        Err(e) => Err(Diagnostic::new(
            Code::IoRead,
            format!("cannot read standard input: {e}"),
        )),
    }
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
            print_failure(&diags, &session.sources, format);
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
