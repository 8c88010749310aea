//! `nsvlac fmt [--check] FILE...`: format `.nsv` files in place with the canonical
//! formatter (`nsvla_compiler::nsv::fmt`).
//!
//! Directories are searched recursively for `*.nsv` files (in sorted order); `-` formats
//! standard input to standard output. Files are rewritten atomically (a temporary file
//! beside the original, then a rename) and only when they change, through
//! `nsvla_support::fs::write_atomic`: a symbolic link is written through to its target,
//! mode and owner are kept, read-only and hard-linked files are refused (`E0002`).
//! A file that is not UTF-8 is a bad input (`E0004`); a leading byte-order mark is dropped. A file with syntax
//! errors is left alone and its errors are printed. Exit codes: 0 all formatted (or, with
//! `--check`, nothing to change); 1 syntax errors, or with `--check` some file would
//! change; 2 an I/O error.

use super::Exit;
use nsvla_compiler::diag::render::{to_text, TextOptions};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_compiler::nsv::fmt;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// .nsv files, or directories to search for .nsv files; `-` reads standard input
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Change nothing: print the files that are not formatted and exit 1 if there are any
    #[arg(long)]
    pub check: bool,
}

#[derive(Default)]
struct Outcome {
    io_error: bool,
    syntax_error: bool,
    would_change: bool,
}

pub fn run(args: Args) -> Exit {
    let mut out = Outcome::default();
    let mut files = Vec::new();
    for p in &args.files {
        if p.as_os_str() == "-" {
            files.push(p.clone());
        } else if p.is_dir() {
            if let Err(e) = collect(p, &mut files) {
                io_error(Code::IoRead, p, &e);
                out.io_error = true;
            }
        } else {
            files.push(p.clone());
        }
    }
    for f in &files {
        if f.as_os_str() == "-" {
            stdin(args.check, &mut out);
        } else {
            one(f, args.check, &mut out);
        }
    }
    if out.io_error {
        Exit::Usage
    } else if out.syntax_error || (args.check && out.would_change) {
        Exit::InputErrors
    } else {
        Exit::Ok
    }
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

fn io_error(code: Code, path: &Path, e: &std::io::Error) {
    let what = if code == Code::IoRead {
        "read"
    } else {
        "write"
    };
    eprintln!("error[{code}]: cannot {what} `{}`: {e}", path.display());
}

/// A file that could not be read (exit 2) or is not UTF-8 text (bad input, exit 1).
fn bad_read(d: &Diagnostic, out: &mut Outcome) {
    eprint!(
        "{}",
        to_text(
            std::slice::from_ref(d),
            &Sources::new(),
            TextOptions::default()
        )
    );
    if d.code == Code::IoRead {
        out.io_error = true;
    } else {
        out.syntax_error = true;
    }
}

fn report(name: &str, text: &str, diags: &[Diagnostic]) {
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
    let color = std::io::stderr().is_terminal();
    eprint!("{}", to_text(&diags, &sources, TextOptions { color }));
}

fn one(path: &Path, check: bool, out: &mut Outcome) {
    let text = match nsvla_compiler::diag::input::read_source(path) {
        Ok(t) => t,
        Err(d) => {
            bad_read(&d, out);
            return;
        }
    };
    let name = path.display().to_string();
    let formatted = match fmt::format(&text) {
        Ok(f) => f,
        Err(diags) => {
            report(&name, &text, &diags);
            out.syntax_error = true;
            return;
        }
    };
    if formatted == text {
        return;
    }
    out.would_change = true;
    if check {
        println!("{name}");
        return;
    }
    if let Err(e) = nsvla_support::fs::write_atomic(path, formatted.as_bytes()) {
        io_error(Code::IoWrite, path, &e);
        out.io_error = true;
    }
}

/// Standard input to standard output; with `--check`, print `<stdin>` instead if it is
/// not formatted.
fn stdin(check: bool, out: &mut Outcome) {
    let text = match super::read_input(Path::new("-")) {
        Ok(t) => t,
        Err(d) => {
            bad_read(&d, out);
            return;
        }
    };
    match fmt::format(&text) {
        Ok(f) => {
            out.would_change |= f != text;
            if check {
                if f != text {
                    println!("<stdin>");
                }
                return;
            }
            let mut so = std::io::stdout().lock();
            if so.write_all(f.as_bytes()).and_then(|_| so.flush()).is_err() {
                out.io_error = true;
            }
        }
        Err(diags) => {
            report("<stdin>", &text, &diags);
            out.syntax_error = true;
        }
    }
}
