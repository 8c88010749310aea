//! One module per sub-command. Each parses nothing itself (clap does) and returns an
//! [`Exit`] code; printing goes through the renderers of `nsvla_compiler::diag` and, for
//! `--format json`, the documents of [`output`]. The conventions every command shares live
//! here: colours ([`color`]), a closed stdout ([`is_broken_pipe`]), command-line errors in
//! JSON ([`usage_error`]), `-` for standard input ([`read_input`]).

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
pub mod generate;
pub mod lsp;
pub mod output;
pub mod run;
pub mod schema;
pub mod semantic;
pub mod test;
pub mod train;

use std::io::IsTerminal;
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
    /// Readable text (diagnostics on stderr)
    #[default]
    Text,
    /// One JSON document on stdout (`nsvlac schema` prints the schemas)
    Json,
}

use nsvla_compiler::diag::{self, render, Code, Diagnostic, Sources};
use nsvla_compiler::driver::Session;
use nsvla_compiler::scene::Scene;
use output::{Body, Document};
use std::io::Write as _;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

/// `--color`: when to colour output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum ColorChoice {
    /// On a terminal, unless `NO_COLOR` is set (and not empty); `CLICOLOR_FORCE` (set, not
    /// `0`) colours even when not on a terminal
    #[default]
    Auto,
    Always,
    Never,
}

static COLOR: AtomicU8 = AtomicU8::new(0);

/// Record the `--color` choice of this run.
pub fn set_color(c: ColorChoice) {
    COLOR.store(c as u8, Ordering::Relaxed);
}

/// The `--color` of a command line, read before clap parses it (so that clap's own
/// messages follow it too); `auto` when absent or not understood.
pub fn color_from_args(argv: &[std::ffi::OsString]) -> ColorChoice {
    let mut choice = ColorChoice::Auto;
    let mut it = argv.iter().map(|a| a.to_string_lossy());
    while let Some(a) = it.next() {
        if a == "--" {
            break;
        }
        let value = match a.strip_prefix("--color") {
            Some("") => it.next().map(|v| v.into_owned()),
            Some(v) if v.starts_with('=') => Some(v[1..].to_string()),
            _ => continue,
        };
        choice = match value.as_deref() {
            Some("always") => ColorChoice::Always,
            Some("never") => ColorChoice::Never,
            _ => ColorChoice::Auto,
        };
    }
    choice
}

/// Whether output to a stream is coloured: `--color always|never` decides; with `auto`,
/// `NO_COLOR` (set and not empty) turns colours off, `CLICOLOR_FORCE` (set and not `0`)
/// on, and otherwise the stream must be a terminal.
pub fn color(is_terminal: bool) -> bool {
    let set = |v: &str| std::env::var_os(v).is_some_and(|x| !x.is_empty());
    match COLOR.load(Ordering::Relaxed) {
        x if x == ColorChoice::Always as u8 => true,
        x if x == ColorChoice::Never as u8 => false,
        _ if set("NO_COLOR") => false,
        _ if set("CLICOLOR_FORCE")
            && std::env::var_os("CLICOLOR_FORCE").is_some_and(|x| x != "0") =>
        {
            true
        }
        _ => is_terminal,
    }
}

/// [`color`] for standard error.
pub fn color_stderr() -> bool {
    color(std::io::stderr().is_terminal())
}

/// [`color`] for standard output.
pub fn color_stdout() -> bool {
    color(std::io::stdout().is_terminal())
}

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// True (and remembered) when a panic is `print!` failing on a closed stdout (the reader
/// of a pipe went away, as `head` does): not a bug, so no internal error is reported.
pub fn is_broken_pipe(info: &std::panic::PanicHookInfo) -> bool {
    let payload = info.payload();
    let msg = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("");
    let closed = msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe");
    if closed {
        STDOUT_CLOSED.store(true, Ordering::Relaxed);
    }
    closed
}

/// Whether stdout was found closed (see [`is_broken_pipe`]).
pub fn stdout_closed() -> bool {
    STDOUT_CLOSED.load(Ordering::Relaxed)
}

/// Write `text` to stdout; a closed stdout ends the program quietly with status 0.
pub fn write_stdout(text: &[u8]) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text).and_then(|_| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
    }
}

/// The format a command line asks for (`--format json` or `--format=json`), read without
/// clap (for command lines clap rejects).
fn wants_json(argv: &[std::ffi::OsString]) -> bool {
    let args: Vec<String> = argv
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    args.iter().any(|a| a == "--format=json")
        || args
            .windows(2)
            .any(|w| w[0] == "--format" && w[1] == "json")
}

/// A command-line error from clap: `--help` and `--version` print as usual; otherwise the
/// message goes to stderr and, when the command line asks for `--format json`, an
/// `nsvlac.usage/1` document to stdout. Exit 2.
pub fn usage_error(e: clap::Error, argv: &[std::ffi::OsString]) -> Exit {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
            Exit::Usage
        } else {
            Exit::Ok
        };
    }
    let _ = e.print();
    if wants_json(argv) {
        let text = e.render().to_string();
        let first = text
            .lines()
            .next()
            .unwrap_or("")
            .trim_start_matches("error: ");
        let mut d = Diagnostic::new(Code::Usage, first.to_string());
        if let Some(usage) = text.lines().find(|l| l.starts_with("Usage:")) {
            d = d.with_help(usage.to_string());
        }
        Document::<UsageError>::failure(&[d], &Sources::new()).print();
    }
    Exit::Usage
}

/// `nsvlac.usage/1`: the command line was not understood (nothing ran).
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct UsageError {}

impl Body for UsageError {
    const KIND: &'static str = "usage";
    const ABOUT: &'static str = "A command line nsvlac did not understand (exit 2): the error is the one diagnostic (E0003).";
}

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

/// Render diagnostics as text on stderr (coloured per [`color_stderr`]).
pub fn eprint_diagnostics(diags: &[Diagnostic], sources: &Sources) {
    if diags.is_empty() {
        return;
    }
    let color = color_stderr();
    eprint!(
        "{}",
        render::to_text(diags, sources, render::TextOptions { color })
    );
}

/// A JSON document on stdout, pretty-printed (the `--format json` output of every
/// sub-command, through [`output::Document::print`]).
pub fn print_json(v: &impl serde::Serialize) {
    let mut text = serde_json::to_string_pretty(v).unwrap_or_default();
    text.push('\n');
    write_stdout(text.as_bytes());
}

/// `nsvlac.compilation/1`: the outcome of `compile` and `check --plan`.
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct Compilation {
    /// The plan IR document (`nsvla.plan/1`, `compiler/schema/plan.schema.json`); `null`
    /// when there are errors.
    pub plan: Option<nsvla_compiler::ir::Plan>,
}

impl Body for Compilation {
    const KIND: &'static str = "compilation";
    const ABOUT: &'static str = "The outcome of `nsvlac compile` and `nsvlac check --plan`: the plan IR document (null on errors) and every diagnostic.";
}

/// Text: the plan on stdout, diagnostics on stderr. JSON: one `nsvlac.compilation/1`
/// document with the plan (or `null`) and every diagnostic.
pub fn emit_compilation(
    out: &nsvla_compiler::driver::Compilation,
    sources: &Sources,
    format: Format,
) -> Exit {
    // A plan is only emitted without errors; a missing plan is always a failure.
    let exit = match exit_for(&out.diagnostics) {
        Exit::Ok if out.plan.is_none() => Exit::InputErrors,
        e => e,
    };
    match format {
        Format::Json => Document::new(
            exit == Exit::Ok,
            &out.diagnostics,
            sources,
            Compilation {
                plan: out.plan.clone(),
            },
        )
        .print(),
        Format::Text => {
            if let Some(plan) = &out.plan {
                write_stdout(nsvla_compiler::ir::text::plan_text(plan).as_bytes());
            }
            eprint_diagnostics(&out.diagnostics, sources);
        }
    }
    exit
}

/// Report the diagnostics that end a command: text on stderr, or a failed document of
/// kind `B` on stdout. Returns their exit code (never `Ok`).
pub fn fail_with<B: Body>(diags: &[Diagnostic], sources: &Sources, format: Format) -> Exit {
    match format {
        Format::Text => eprint_diagnostics(diags, sources),
        Format::Json => Document::<B>::failure(diags, sources).print(),
    }
    exit_for(diags).max_severity()
}

/// [`fail_with`] for one diagnostic outside any source file.
pub fn fail<B: Body>(d: Diagnostic, format: Format) -> Exit {
    fail_with::<B>(std::slice::from_ref(&d), &Sources::new(), format)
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

/// The scene named by `--scene` (`-`: standard input, BDDL or `.nsv`), or the default
/// scene. On failure the diagnostics are printed in `format` (a failed document of kind
/// `B`) and the exit code returned. The warnings of a scene that loads are printed (text)
/// or returned, for the command's document (JSON).
pub fn load_scene<B: Body>(
    session: &mut Session,
    path: Option<&std::path::Path>,
    format: Format,
) -> Result<(Scene, Vec<Diagnostic>), Exit> {
    let Some(path) = path else {
        return Ok((session.default_scene(), Vec::new()));
    };
    let (scene, diags) = if path.as_os_str() == "-" {
        match read_input(path) {
            Ok(text) => session.load_scene_text("<stdin>", &text, std::path::Path::new(".")),
            Err(d) => (None, vec![d]),
        }
    } else {
        session.load_scene(path)
    };
    match scene {
        Some(s) if !diag::has_errors(&diags) => {
            if format == Format::Text {
                eprint_diagnostics(&diags, &session.sources);
                return Ok((s, Vec::new()));
            }
            Ok((s, diags))
        }
        _ => Err(fail_with::<B>(&diags, &session.sources, format)),
    }
}

/// The text of a plan file as the plan checker reads it: a plan IR document or the strict
/// array as it is; an `nsvlac.compilation/1` document (what `compile --format json` prints)
/// reduced to its `plan`, every other byte outside it blanked (line breaks kept), so that
/// spans and line numbers still point into the file.
pub fn plan_input(text: &str) -> String {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(text) else {
        return text.to_string();
    };
    let ours = v.get("format").and_then(|f| f.as_str())
        == Some(output::Tag::<Compilation>::name().as_str());
    let span = match v.get("plan") {
        Some(p) if ours && p.is_object() => {
            nsvla_compiler::ir::jsonloc::SpanMap::new(text).span("/plan")
        }
        _ => None,
    };
    let Some(span) = span else {
        return text.to_string();
    };
    text.char_indices()
        .map(|(i, c)| {
            if span.contains(&i) || c == '\n' {
                c.to_string()
            } else {
                " ".repeat(c.len_utf8())
            }
        })
        .collect()
}

/// Standard input may be read once: `-` named for two inputs is a usage error.
pub fn one_stdin(inputs: &[Option<&std::path::Path>]) -> Result<(), Diagnostic> {
    let n = inputs
        .iter()
        .filter(|p| p.is_some_and(|p| p.as_os_str() == "-"))
        .count();
    if n > 1 {
        return Err(Diagnostic::new(
            Code::Usage,
            "`-` (standard input) is named for more than one input",
        )
        .with_help("read one of them from a file"));
    }
    Ok(())
}

impl Exit {
    /// A failure exit, never `Ok` (used when a phase failed without its own error code).
    pub fn max_severity(self) -> Exit {
        if self == Exit::Ok {
            Exit::InputErrors
        } else {
            self
        }
    }
}
