//! `nsvlac fmt [--check] FILE...`: format `.nsv` files in place with the canonical
//! formatter (`nsvla_compiler::nsv::fmt`).
//!
//! Directories are searched recursively for `*.nsv` files (in sorted order); `-` formats
//! standard input to standard output. Files are rewritten atomically (a temporary file
//! beside the original, then a rename) and only when they change, through
//! `nsvla_support::fs::write_atomic`: a symbolic link is written through to its target,
//! mode and owner are kept, read-only and hard-linked files are refused (`E0002`).
//! A file that is not UTF-8 is a bad input (`E0004`); a leading byte-order mark is
//! dropped. A file with syntax errors is left alone and its errors are printed.
//! `--format json` prints one `nsvlac.fmt/1` document instead (per file: changed,
//! written, its diagnostics; for `-` the formatted text). Exit codes: 0 all formatted
//! (or, with `--check`, nothing to change); 1 syntax errors or a file that is not UTF-8,
//! or with `--check` some file would change; 2 an I/O error.

use super::output::{Body, Document};
use super::{color_stderr, write_stdout, Exit, Format};
use nsvla_compiler::diag::render::{to_json_diagnostics, to_text, JsonDiagnostic, TextOptions};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_compiler::nsv::fmt;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// .nsv files, or directories to search for .nsv files; `-` reads standard input
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Change nothing: print the files that are not formatted and exit 1 if there are any
    #[arg(long)]
    pub check: bool,
    /// Output format: text, or one `nsvlac.fmt/1` JSON document
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// `nsvlac.fmt/1`: what `nsvlac fmt` did to each file.
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct Formatted {
    pub files: Vec<FormattedFile>,
    /// `--check`: nothing was written.
    pub check: bool,
}

impl Body for Formatted {
    const KIND: &'static str = "fmt";
    const ABOUT: &'static str = "`nsvlac fmt`: per file whether it was not formatted (`changed`), whether it was rewritten, its syntax or I/O errors, and for standard input the formatted text.";
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct FormattedFile {
    /// The path, or `<stdin>`.
    pub file: String,
    /// The file was not in the canonical format.
    pub changed: bool,
    /// The file was rewritten (never with `--check`, never for standard input).
    pub written: bool,
    /// Standard input formatted (without `--check`); `null` otherwise.
    pub text: Option<String>,
    /// Syntax errors (the file is left alone) or I/O errors.
    pub diagnostics: Vec<JsonDiagnostic>,
}

struct Run {
    format: Format,
    check: bool,
    io_error: bool,
    syntax_error: bool,
    would_change: bool,
    files: Vec<FormattedFile>,
}

impl Run {
    fn entry(&mut self, name: &str) -> &mut FormattedFile {
        self.files.push(FormattedFile {
            file: name.to_string(),
            changed: false,
            written: false,
            text: None,
            diagnostics: Vec::new(),
        });
        self.files.last_mut().expect("just pushed")
    }

    /// An I/O error: text on stderr, or on the file's entry.
    fn io_error(&mut self, code: Code, path: &Path, e: &std::io::Error) {
        self.io_error = true;
        let what = if code == Code::IoRead {
            "read"
        } else {
            "write"
        };
        let d = Diagnostic::new(code, format!("cannot {what} `{}`: {e}", path.display()));
        self.report(&path.display().to_string(), "", &[d]);
    }

    /// A file that could not be read (exit 2) or is not UTF-8 text (bad input, exit 1).
    fn bad_read(&mut self, name: &str, d: Diagnostic) {
        if d.code == Code::IoRead {
            self.io_error = true;
        } else {
            self.syntax_error = true;
        }
        self.report(name, "", &[d]);
    }

    /// Diagnostics of `name` (text: rendered on stderr against `text`).
    fn report(&mut self, name: &str, text: &str, diags: &[Diagnostic]) {
        let mut sources = Sources::new();
        let id = sources.add(name, text);
        let diags: Vec<Diagnostic> = diags
            .iter()
            .cloned()
            .map(|mut d| {
                // `format` parses with source 0; re-point the labels at the table built here.
                if let Some(p) = d.primary.as_mut() {
                    p.source = id;
                }
                d.secondary.iter_mut().for_each(|l| l.source = id);
                d.fixes.iter_mut().for_each(|f| f.source = id);
                d
            })
            .collect();
        match self.format {
            Format::Text => {
                let color = color_stderr();
                eprint!("{}", to_text(&diags, &sources, TextOptions { color }));
            }
            Format::Json => {
                let json = to_json_diagnostics(&diags, &sources);
                match self.files.last_mut().filter(|f| f.file == name) {
                    Some(f) => f.diagnostics.extend(json),
                    None => self.entry(name).diagnostics.extend(json),
                }
            }
        }
    }
}

pub fn run(args: Args) -> Exit {
    let mut run = Run {
        format: args.format,
        check: args.check,
        io_error: false,
        syntax_error: false,
        would_change: false,
        files: Vec::new(),
    };
    let mut files = Vec::new();
    for p in &args.files {
        if p.as_os_str() == "-" {
            files.push(p.clone());
        } else if p.is_dir() {
            if let Err(e) = collect(p, &mut files) {
                run.io_error(Code::IoRead, p, &e);
            }
        } else {
            files.push(p.clone());
        }
    }
    for f in &files {
        if f.as_os_str() == "-" {
            stdin(&mut run);
        } else {
            one(f, &mut run);
        }
    }
    let exit = if run.io_error {
        Exit::Usage
    } else if run.syntax_error || (args.check && run.would_change) {
        Exit::InputErrors
    } else {
        Exit::Ok
    };
    if args.format == Format::Json {
        let body = Formatted {
            files: run.files,
            check: args.check,
        };
        Document::new(exit == Exit::Ok, &[], &Sources::new(), body).print();
    }
    exit
}

/// `*.nsv` files under `dir`, sorted, recursively (hidden directories skipped).
fn collect(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    entries.sort();
    for p in entries {
        let hidden = p
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with('.'));
        if p.is_dir() {
            if !hidden {
                collect(&p, out)?;
            }
        } else if p.extension().is_some_and(|e| e == "nsv") {
            out.push(p);
        }
    }
    Ok(())
}

fn one(path: &Path, run: &mut Run) {
    let text = match nsvla_compiler::diag::input::read_source(path) {
        Ok(t) => t,
        Err(d) => return run.bad_read(&path.display().to_string(), d),
    };
    let name = path.display().to_string();
    run.entry(&name);
    let formatted = match fmt::format(&text) {
        Ok(f) => f,
        Err(diags) => {
            run.report(&name, &text, &diags);
            run.syntax_error = true;
            return;
        }
    };
    if formatted == text {
        return;
    }
    run.would_change = true;
    if let Some(f) = run.files.last_mut() {
        f.changed = true;
    }
    if run.check {
        if run.format == Format::Text {
            write_stdout(format!("{name}\n").as_bytes());
        }
        return;
    }
    match nsvla_support::fs::write_atomic(path, formatted.as_bytes()) {
        Ok(()) => {
            if let Some(f) = run.files.last_mut() {
                f.written = true;
            }
        }
        Err(e) => run.io_error(Code::IoWrite, path, &e),
    }
}

/// Standard input to standard output (JSON: into the document); with `--check`, print
/// `<stdin>` instead if it is not formatted.
fn stdin(run: &mut Run) {
    let text = match super::read_input(Path::new("-")) {
        Ok(t) => t,
        Err(d) => return run.bad_read("<stdin>", d),
    };
    run.entry("<stdin>");
    match fmt::format(&text) {
        Ok(f) => {
            let changed = f != text;
            run.would_change |= changed;
            if let Some(e) = run.files.last_mut() {
                e.changed = changed;
            }
            match (run.check, run.format) {
                (true, Format::Text) if changed => write_stdout(b"<stdin>\n"),
                (true, _) => {}
                (false, Format::Text) => write_stdout(f.as_bytes()),
                (false, Format::Json) => {
                    if let Some(e) = run.files.last_mut() {
                        e.text = Some(f);
                    }
                }
            }
        }
        Err(diags) => {
            run.report("<stdin>", &text, &diags);
            run.syntax_error = true;
        }
    }
}
