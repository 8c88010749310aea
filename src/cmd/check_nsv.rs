//! `nsvlac check FILE.nsv ...`: check `.nsv` files (`nsvla_compiler::nsvtest`).
//!
//! Each file is loaded in a fresh session over stdlib (a file of stdlib itself, such as
//! `stdlib/lexicon.nsv`, over the stdlib files loaded before it): syntax and declaration checks, its
//! vocabulary added, its imports read; then every plan is checked against its scene by
//! the driver's checker (`E0812`/`E0301` for arguments, `E0401` with the failing step, the
//! unmet precondition and the repair hint, `E0404` for a scene goal not reached). Plans a
//! test checks while expecting an error are left to `nsvlac test`. Text goes to stderr
//! (ariadne), followed by one summary line per file on stdout; `--format json` prints
//! `{"files": [{"file", "ok", "plans": [{"name", "valid", "steps"}], "diagnostics"}]}`.
//! `-` reads a file from standard input. Exit codes: 0 no errors; 1 errors; 2 a file
//! cannot be read.

use super::{eprint_diagnostics, exit_for, print_json, read_input, Exit, Format};
use nsvla_compiler::diag::{render, Diagnostic};
use nsvla_compiler::driver::Session;
use nsvla_compiler::nsvtest;
use serde_json::json;

/// Called by `check.rs` for `nsvlac check FILE.nsv ...` (`-`: standard input).
pub fn run(files: &[std::path::PathBuf], format: Format) -> Exit {
    // `-` is standard input (imports relative to the current directory).
    let stdin = files.iter().any(|f| f.as_os_str() == "-");
    let named: Vec<std::path::PathBuf> = files
        .iter()
        .filter(|f| f.as_os_str() != "-")
        .cloned()
        .collect();
    let mut files = match super::test::files_of(&named) {
        Ok(f) => f,
        Err(e) => return e,
    };
    if stdin {
        files.insert(0, std::path::PathBuf::from("-"));
    }
    if files.is_empty() {
        eprintln!("error[E0003]: no .nsv files to check");
        return Exit::Usage;
    }
    let mut all: Vec<Diagnostic> = Vec::new();
    let mut docs = Vec::new();
    for f in &files {
        // One of stdlib's own files is checked against the stdlib files before it.
        let mut session = Session::for_stdlib_file(f).unwrap_or_default();
        let loaded = if f.as_os_str() == "-" {
            match read_input(f) {
                Ok(text) => nsvtest::load_text(&mut session, "<stdin>", &text, Some(".".into())),
                Err(d) => {
                    all.push(d.clone());
                    eprint_diagnostics(&[d], &session.sources);
                    continue;
                }
            }
        } else {
            nsvtest::load_file(&mut session, f)
        };
        let mut diags = loaded.diagnostics.clone();
        let checks = nsvtest::check_plans(&mut session, &loaded);
        let mut plans = Vec::new();
        for (name, c) in &checks {
            diags.extend(c.diagnostics.iter().cloned());
            plans.push(json!({
                "name": name,
                "valid": c.ran && !nsvla_compiler::diag::has_errors(&c.diagnostics),
                "steps": c.steps,
            }));
        }
        let errors = diags.iter().filter(|d| d.is_error()).count();
        match format {
            Format::Text => {
                eprint_diagnostics(&diags, &session.sources);
                let valid = plans.iter().filter(|p| p["valid"] == true).count();
                println!(
                    "{}: {} plan{} checked, {valid} valid; {errors} error{}",
                    f.display(),
                    plans.len(),
                    if plans.len() == 1 { "" } else { "s" },
                    if errors == 1 { "" } else { "s" }
                );
            }
            Format::Json => docs.push(json!({
                "file": f.display().to_string(),
                "ok": errors == 0,
                "plans": plans,
                "diagnostics": render::to_json(&diags, &session.sources),
            })),
        }
        all.extend(diags);
    }
    if format == Format::Json {
        print_json(&json!({ "files": docs }));
    }
    exit_for(&all)
}
