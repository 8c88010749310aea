//! `nsvlac check FILE.nsv ...`: check `.nsv` files (`nsvla_compiler::nsvtest`).
//!
//! Each file is loaded in a fresh session over stdlib (a file of stdlib itself, such as
//! `stdlib/lexicon.nsv`, over the stdlib files loaded before it): syntax and declaration checks, its
//! vocabulary added, its imports read; then every plan is checked against its scene by
//! the driver's checker (`E0812`/`E0301` for arguments, `E0401` with the failing step, the
//! unmet precondition and the repair hint, `E0404` for a scene goal not reached). Plans a
//! test checks while expecting an error are left to `nsvlac test`. Text goes to stderr
//! (ariadne), followed by one summary line per file on stdout; `--format json` prints one
//! `nsvlac.check/1` document (`{files: [{file, ok, plans: [{name, valid, steps}],
//! diagnostics}]}`). `-` reads a file from standard input. Exit codes: 0 no errors; 1
//! errors; 2 a file cannot be read.

use super::output::{Body, Document};
use super::{eprint_diagnostics, exit_for, fail, read_input, write_stdout, Exit, Format};
use nsvla_compiler::diag::render::{to_json_diagnostics, JsonDiagnostic};
use nsvla_compiler::diag::{Diagnostic, Sources};
use nsvla_compiler::driver::Session;
use nsvla_compiler::nsvtest;

/// `nsvlac.check/1`: the `.nsv` files checked by `nsvlac check FILE.nsv...`.
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct Checked {
    pub files: Vec<CheckedFile>,
}

impl Body for Checked {
    const KIND: &'static str = "check";
    const ABOUT: &'static str = "`nsvlac check FILE.nsv...`: every file with its plans (checked against their scenes) and its diagnostics.";
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct CheckedFile {
    pub file: String,
    /// No error in the file or its plans.
    pub ok: bool,
    pub plans: Vec<CheckedPlan>,
    pub diagnostics: Vec<JsonDiagnostic>,
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct CheckedPlan {
    pub name: String,
    /// The checker ran and found no error.
    pub valid: bool,
    /// The steps as checked, `op arg...` (inserted steps included).
    pub steps: Vec<String>,
}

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
        Err(d) => return fail::<Checked>(d, format),
    };
    if stdin {
        files.insert(0, std::path::PathBuf::from("-"));
    }
    if files.is_empty() {
        let d = Diagnostic::new(nsvla_compiler::diag::Code::Usage, "no .nsv files to check");
        return fail::<Checked>(d, format);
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
                    if format == Format::Text {
                        eprint_diagnostics(std::slice::from_ref(&d), &session.sources);
                    }
                    docs.push(CheckedFile {
                        file: "<stdin>".into(),
                        ok: false,
                        plans: Vec::new(),
                        diagnostics: to_json_diagnostics(
                            std::slice::from_ref(&d),
                            &session.sources,
                        ),
                    });
                    all.push(d);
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
            plans.push(CheckedPlan {
                name: name.clone(),
                valid: c.ran && !nsvla_compiler::diag::has_errors(&c.diagnostics),
                steps: c.steps.clone(),
            });
        }
        let errors = diags.iter().filter(|d| d.is_error()).count();
        match format {
            Format::Text => {
                eprint_diagnostics(&diags, &session.sources);
                let valid = plans.iter().filter(|p| p.valid).count();
                write_stdout(
                    format!(
                        "{}: {} plan{} checked, {valid} valid; {errors} error{}\n",
                        f.display(),
                        plans.len(),
                        if plans.len() == 1 { "" } else { "s" },
                        if errors == 1 { "" } else { "s" }
                    )
                    .as_bytes(),
                );
            }
            Format::Json => docs.push(CheckedFile {
                file: f.display().to_string(),
                ok: errors == 0,
                plans,
                diagnostics: to_json_diagnostics(&diags, &session.sources),
            }),
        }
        all.extend(diags);
    }
    let exit = exit_for(&all);
    if format == Format::Json {
        // The files carry their diagnostics; the document's own list is for problems
        // outside any file (none here).
        Document::new(
            exit == Exit::Ok,
            &[],
            &Sources::new(),
            Checked { files: docs },
        )
        .print();
    }
    exit
}
