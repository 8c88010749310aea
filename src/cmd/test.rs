//! `nsvlac test [PATH...]`: run the plan unit tests (`test "..." { ... }`) of `.nsv` files
//! (`nsvla_compiler::nsvtest`).
//!
//! Paths are files or directories searched recursively for `*.nsv` (sorted; hidden
//! directories and `target/` skipped); with no path, `examples/`. Each file runs in a fresh
//! session over stdlib. Output (text): one line per test, `ok` or `FAILED`, its name and
//! `file:line`; then, for each failure, the differences and what the action reported; then
//! exactly `N passed, N failed`. A file with errors of its own (syntax, declarations, an
//! import that cannot be read) prints them and counts as one failure besides its tests'.
//! `--format json` prints one document instead. Exit codes: 0 every test passed; 1 a test
//! or a file failed; 2 usage (a path that does not exist, no `.nsv` file found).

use super::{print_json, Exit, Format};
use nsvla_compiler::diag::render::{self, TextOptions};
use nsvla_compiler::diag::{Diagnostic, Sources};
use nsvla_compiler::nsvtest::{self, FileReport};
use serde_json::json;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// .nsv files, or directories to search for .nsv files (default: examples/)
    pub paths: Vec<PathBuf>,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// `*.nsv` files under `dir`, sorted, recursively (hidden directories and `target` skipped).
pub fn collect(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    entries.sort();
    for p in entries {
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if p.is_dir() {
            if !name.starts_with('.') && name != "target" {
                collect(&p, out)?;
            }
        } else if p.extension().is_some_and(|e| e == "nsv") {
            out.push(p);
        }
    }
    Ok(())
}

/// The files named by `paths` (directories expanded); `Err` is a usage error, printed.
pub fn files_of(paths: &[PathBuf]) -> Result<Vec<PathBuf>, Exit> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            if let Err(e) = collect(p, &mut files) {
                eprintln!("error[E0001]: cannot read `{}`: {e}", p.display());
                return Err(Exit::Usage);
            }
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            eprintln!("error[E0001]: `{}` does not exist", p.display());
            return Err(Exit::Usage);
        }
    }
    // A file named twice (or inside two named directories) runs once.
    let mut seen = std::collections::BTreeSet::new();
    files.retain(|f| seen.insert(std::fs::canonicalize(f).unwrap_or_else(|_| f.clone())));
    Ok(files)
}

fn line_of(sources: &Sources, r: &FileReport, offset: usize) -> usize {
    sources.line_col(r.loaded.source, offset).0 + 1
}

pub fn run(args: Args) -> Exit {
    let paths = if args.paths.is_empty() {
        vec![PathBuf::from("examples")]
    } else {
        args.paths.clone()
    };
    let files = match files_of(&paths) {
        Ok(f) => f,
        Err(e) => return e,
    };
    if files.is_empty() {
        eprintln!(
            "error[E0003]: no .nsv files in {}",
            paths
                .iter()
                .map(|p| format!("`{}`", p.display()))
                .collect::<Vec<_>>()
                .join(", ")
        );
        return Exit::Usage;
    }
    let color = std::io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    let (mut passed, mut failed) = (0usize, 0usize);
    let mut json_files = Vec::new();
    let mut failure_text = String::new();
    for f in &files {
        let (session, report) = nsvtest::test_file(f);
        let sources = &session.sources;
        let name = &report.loaded.name;
        let file_errors: Vec<&Diagnostic> = report
            .loaded
            .diagnostics
            .iter()
            .filter(|d| d.is_error())
            .collect();
        if !file_errors.is_empty() {
            failed += 1;
        }
        for t in &report.tests {
            if t.passed() {
                passed += 1;
            } else {
                failed += 1;
            }
        }
        match args.format {
            Format::Text => {
                if !file_errors.is_empty() {
                    println!("FAILED {name} (the file has errors)");
                    failure_text.push_str(&format!("---- {name} ----\n"));
                    let owned: Vec<Diagnostic> = file_errors.iter().map(|d| (*d).clone()).collect();
                    failure_text.push_str(&render::to_text(&owned, sources, TextOptions { color }));
                    failure_text.push('\n');
                }
                for t in &report.tests {
                    let line = line_of(sources, &report, t.name_span.start);
                    let status = if t.passed() { "ok    " } else { "FAILED" };
                    println!("{status} {name}:{line}  {}", t.name);
                    if t.passed() {
                        continue;
                    }
                    failure_text.push_str(&format!("---- {name}:{line}  {} ----\n", t.name));
                    for fl in &t.failures {
                        let l = line_of(sources, &report, fl.span.start);
                        failure_text.push_str(&format!("line {l}: {}\n", fl.message));
                        for d in fl.diff().lines() {
                            failure_text.push_str(&format!("    {d}\n"));
                        }
                    }
                    let shown: Vec<Diagnostic> = t
                        .diagnostics
                        .iter()
                        .filter(|d| d.severity != nsvla_compiler::diag::Severity::Note)
                        .cloned()
                        .collect();
                    if !shown.is_empty() {
                        failure_text.push_str("the action reported:\n");
                        failure_text.push_str(&render::to_text(
                            &shown,
                            sources,
                            TextOptions { color },
                        ));
                    }
                    failure_text.push('\n');
                }
            }
            Format::Json => {
                let tests: Vec<_> = report
                    .tests
                    .iter()
                    .map(|t| {
                        json!({
                            "name": t.name,
                            "line": line_of(sources, &report, t.name_span.start),
                            "passed": t.passed(),
                            "failures": t.failures.iter().map(|fl| json!({
                                "kind": fl.kind,
                                "message": fl.message,
                                "line": line_of(sources, &report, fl.span.start),
                                "span": [fl.span.start, fl.span.end],
                                "expected": fl.expected,
                                "actual": fl.actual,
                            })).collect::<Vec<_>>(),
                            "steps": t.steps,
                            "diagnostics": render::to_json(&t.diagnostics, sources),
                        })
                    })
                    .collect();
                json_files.push(json!({
                    "file": name,
                    "ok": file_errors.is_empty(),
                    "diagnostics": render::to_json(&report.loaded.diagnostics, sources),
                    "tests": tests,
                }));
            }
        }
    }
    match args.format {
        Format::Text => {
            if !failure_text.is_empty() {
                println!("\nfailures:\n\n{}", failure_text.trim_end());
                println!();
            }
            println!("{passed} passed, {failed} failed");
        }
        Format::Json => {
            let doc = json!({"files": json_files, "passed": passed, "failed": failed});
            print_json(&doc);
        }
    }
    if failed > 0 {
        Exit::InputErrors
    } else {
        Exit::Ok
    }
}
