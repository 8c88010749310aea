//! `nsvlac test [PATH...]`: run the plan unit tests (`test "..." { ... }`) of `.nsv` files
//! (`nsvla_compiler::nsvtest`).
//!
//! Paths are files or directories searched recursively for `*.nsv` (sorted; hidden
//! directories and `target/` skipped); `-` reads one file from standard input (imports
//! relative to the current directory); with no path, `examples/`. Each file runs in a
//! fresh session over stdlib. `--filter PATTERN` runs only the tests whose name contains
//! PATTERN (files without such a test are left out). Output (text): one line per test,
//! `ok` or `FAILED`, its name and `file:line`; then, for each failure, the differences and
//! what the action reported; then exactly `N passed, N failed` (after `N filtered out`
//! when a filter left tests out). A file with errors of its own (syntax, declarations, an
//! import that cannot be read) prints them and counts as one failure besides its tests'.
//! `--format json` prints one `nsvlac.test/1` document instead, `--format junit` a JUnit
//! XML report (one `testsuite` per file) for CI systems. Exit codes: 0 every test passed;
//! 1 a test or a file failed; 2 usage (a path that does not exist, no `.nsv` file found).

use super::output::{Body, Document};
use super::{color_stdout, fail, read_input, write_stdout, Exit, Format};
use nsvla_compiler::diag::render::{self, to_json_diagnostics, JsonDiagnostic, TextOptions};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_compiler::driver::Session;
use nsvla_compiler::nsvtest::{self, FileReport};
use std::path::{Path, PathBuf};

/// `--format` of `nsvlac test`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum TestFormat {
    /// Readable text
    #[default]
    Text,
    /// One `nsvlac.test/1` JSON document
    Json,
    /// A JUnit XML report
    Junit,
}

#[derive(clap::Args)]
pub struct Args {
    /// .nsv files, or directories to search for .nsv files (default: examples/); `-` reads
    /// one file from standard input
    pub paths: Vec<PathBuf>,
    /// Run only the tests whose name contains this text
    #[arg(long, value_name = "PATTERN")]
    pub filter: Option<String>,
    #[arg(long, value_enum, default_value_t)]
    pub format: TestFormat,
}

/// `nsvlac.test/1`: the outcome of `nsvlac test`.
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct TestRun {
    pub files: Vec<TestedFile>,
    pub passed: usize,
    pub failed: usize,
    /// Tests `--filter` left out.
    pub filtered_out: usize,
}

impl Body for TestRun {
    const KIND: &'static str = "test";
    const ABOUT: &'static str = "`nsvlac test`: every file with its tests, their failures and what their actions reported; the totals.";
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct TestedFile {
    pub file: String,
    /// The file has no error of its own.
    pub ok: bool,
    /// The file's own diagnostics (syntax, declarations, imports).
    pub diagnostics: Vec<JsonDiagnostic>,
    pub tests: Vec<TestCase>,
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct TestCase {
    pub name: String,
    /// 1-based line of the test's name.
    pub line: usize,
    pub passed: bool,
    pub failures: Vec<TestFailure>,
    /// The steps the action produced (`op value...`), if it produced a plan.
    pub steps: Vec<String>,
    /// What the action reported.
    pub diagnostics: Vec<JsonDiagnostic>,
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct TestFailure {
    /// `plan`, `ops`, `goal`, `error`, ... (what was expected).
    pub kind: String,
    pub message: String,
    pub line: usize,
    /// Byte range in the file.
    pub span: [usize; 2],
    pub expected: Vec<String>,
    pub actual: Vec<String>,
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

/// The files named by `paths` (directories expanded); `Err` is a usage error.
pub fn files_of(paths: &[PathBuf]) -> Result<Vec<PathBuf>, Diagnostic> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            collect(p, &mut files).map_err(|e| {
                Diagnostic::new(Code::IoRead, format!("cannot read `{}`: {e}", p.display()))
            })?;
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            return Err(Diagnostic::new(
                Code::IoRead,
                format!("`{}` does not exist", p.display()),
            ));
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

/// Load one file (`-`: standard input), keep the tests `filter` selects, run them.
/// `None` when the filter selects none of its tests.
fn run_file(
    f: &Path,
    filter: Option<&str>,
    filtered_out: &mut usize,
) -> Result<Option<(Session, FileReport)>, Diagnostic> {
    let mut session = Session::new();
    let mut loaded = if f.as_os_str() == "-" {
        let text = read_input(f)?;
        nsvtest::load_text(&mut session, "<stdin>", &text, Some(".".into()))
    } else {
        nsvtest::load_file(&mut session, f)
    };
    if let Some(pat) = filter {
        let before = loaded.module.tests.len();
        loaded.module.tests.retain(|t| t.name.contains(pat));
        *filtered_out += before - loaded.module.tests.len();
        if loaded.module.tests.is_empty() {
            return Ok(None);
        }
    }
    let tests = nsvtest::run_tests(&mut session, &loaded);
    Ok(Some((session, FileReport { loaded, tests })))
}

pub fn run(args: Args) -> Exit {
    let json = if args.format == TestFormat::Json {
        Format::Json
    } else {
        Format::Text
    };
    let paths = if args.paths.is_empty() {
        vec![PathBuf::from("examples")]
    } else {
        args.paths.clone()
    };
    let stdin = paths.iter().filter(|p| p.as_os_str() == "-").count();
    if stdin > 1 {
        let d = Diagnostic::new(Code::Usage, "`-` (standard input) is named twice");
        return fail::<TestRun>(d, json);
    }
    let named: Vec<PathBuf> = paths
        .iter()
        .filter(|p| p.as_os_str() != "-")
        .cloned()
        .collect();
    let mut files = match files_of(&named) {
        Ok(f) => f,
        Err(d) => return fail::<TestRun>(d, json),
    };
    if stdin == 1 {
        files.insert(0, PathBuf::from("-"));
    }
    if files.is_empty() {
        let d = Diagnostic::new(
            Code::Usage,
            format!(
                "no .nsv files in {}",
                paths
                    .iter()
                    .map(|p| format!("`{}`", p.display()))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        );
        return fail::<TestRun>(d, json);
    }
    let color = args.format == TestFormat::Text && color_stdout();
    let mut run = TestRun::default();
    let mut text = String::new();
    let mut failure_text = String::new();
    let mut junit = String::new();
    for f in &files {
        let (session, report) = match run_file(f, args.filter.as_deref(), &mut run.filtered_out) {
            Ok(Some(x)) => x,
            Ok(None) => continue,
            Err(d) => return fail::<TestRun>(d, json),
        };
        let sources = &session.sources;
        let name = &report.loaded.name;
        let file_errors: Vec<Diagnostic> = report
            .loaded
            .diagnostics
            .iter()
            .filter(|d| d.is_error())
            .cloned()
            .collect();
        if !file_errors.is_empty() {
            run.failed += 1;
        }
        let file_passed = report.tests.iter().filter(|t| t.passed()).count();
        run.passed += file_passed;
        run.failed += report.tests.len() - file_passed;
        match args.format {
            TestFormat::Text => {
                if !file_errors.is_empty() {
                    text.push_str(&format!("FAILED {name} (the file has errors)\n"));
                    failure_text.push_str(&format!("---- {name} ----\n"));
                    failure_text.push_str(&render::to_text(
                        &file_errors,
                        sources,
                        TextOptions { color },
                    ));
                    failure_text.push('\n');
                }
                for t in &report.tests {
                    let line = line_of(sources, &report, t.name_span.start);
                    let status = if t.passed() { "ok    " } else { "FAILED" };
                    text.push_str(&format!("{status} {name}:{line}  {}\n", t.name));
                    if !t.passed() {
                        failure_text.push_str(&failure_details(sources, &report, t, color));
                    }
                }
            }
            TestFormat::Json => run
                .files
                .push(json_file(sources, &report, file_errors.is_empty())),
            TestFormat::Junit => junit.push_str(&junit_suite(sources, &report, &file_errors)),
        }
    }
    match args.format {
        TestFormat::Text => {
            if !failure_text.is_empty() {
                text.push_str(&format!("\nfailures:\n\n{}\n\n", failure_text.trim_end()));
            }
            if run.filtered_out > 0 {
                text.push_str(&format!("{} filtered out\n", run.filtered_out));
            }
            text.push_str(&format!("{} passed, {} failed\n", run.passed, run.failed));
            write_stdout(text.as_bytes());
        }
        TestFormat::Json => {
            let ok = run.failed == 0;
            Document::new(ok, &[], &Sources::new(), run).print();
            return if ok { Exit::Ok } else { Exit::InputErrors };
        }
        TestFormat::Junit => {
            let tests = run.passed + run.failed;
            write_stdout(
                format!(
                    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"nsvlac test\" tests=\"{tests}\" failures=\"{}\">\n{junit}</testsuites>\n",
                    run.failed
                )
                .as_bytes(),
            );
        }
    }
    if run.failed > 0 {
        Exit::InputErrors
    } else {
        Exit::Ok
    }
}

/// The text block of a failed test: each failure with its diff, then what the action
/// reported (notes left out).
fn failure_details(
    sources: &Sources,
    report: &FileReport,
    t: &nsvtest::TestResult,
    color: bool,
) -> String {
    let name = &report.loaded.name;
    let line = line_of(sources, report, t.name_span.start);
    let mut out = format!("---- {name}:{line}  {} ----\n", t.name);
    for fl in &t.failures {
        let l = line_of(sources, report, fl.span.start);
        out.push_str(&format!("line {l}: {}\n", fl.message));
        for d in fl.diff().lines() {
            out.push_str(&format!("    {d}\n"));
        }
    }
    let shown: Vec<Diagnostic> = t
        .diagnostics
        .iter()
        .filter(|d| d.severity != nsvla_compiler::diag::Severity::Note)
        .cloned()
        .collect();
    if !shown.is_empty() {
        out.push_str("the action reported:\n");
        out.push_str(&render::to_text(&shown, sources, TextOptions { color }));
    }
    out.push('\n');
    out
}

fn json_file(sources: &Sources, report: &FileReport, ok: bool) -> TestedFile {
    let tests = report
        .tests
        .iter()
        .map(|t| TestCase {
            name: t.name.clone(),
            line: line_of(sources, report, t.name_span.start),
            passed: t.passed(),
            failures: t
                .failures
                .iter()
                .map(|fl| TestFailure {
                    kind: serde_json::to_value(fl.kind)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default(),
                    message: fl.message.clone(),
                    line: line_of(sources, report, fl.span.start),
                    span: [fl.span.start, fl.span.end],
                    expected: fl.expected.clone(),
                    actual: fl.actual.clone(),
                })
                .collect(),
            steps: t.steps.clone(),
            diagnostics: to_json_diagnostics(&t.diagnostics, sources),
        })
        .collect();
    TestedFile {
        file: report.loaded.name.clone(),
        ok,
        diagnostics: to_json_diagnostics(&report.loaded.diagnostics, sources),
        tests,
    }
}

/// Text escaped for XML attributes and character data.
fn xml(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Characters XML 1.0 cannot carry at all.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// One `<testsuite>` per file; the file's own errors are one more failing test case.
fn junit_suite(sources: &Sources, report: &FileReport, file_errors: &[Diagnostic]) -> String {
    let name = xml(&report.loaded.name);
    let failures =
        report.tests.iter().filter(|t| !t.passed()).count() + usize::from(!file_errors.is_empty());
    let tests = report.tests.len() + usize::from(!file_errors.is_empty());
    let mut out =
        format!("  <testsuite name=\"{name}\" tests=\"{tests}\" failures=\"{failures}\">\n");
    if !file_errors.is_empty() {
        let text = render::to_text(file_errors, sources, TextOptions { color: false });
        out.push_str(&format!(
            "    <testcase name=\"(the file has errors)\" classname=\"{name}\" file=\"{name}\">\n      <failure message=\"the file has errors\">{}</failure>\n    </testcase>\n",
            xml(&text)
        ));
    }
    for t in &report.tests {
        let line = line_of(sources, report, t.name_span.start);
        out.push_str(&format!(
            "    <testcase name=\"{}\" classname=\"{name}\" file=\"{name}\" line=\"{line}\"",
            xml(&t.name)
        ));
        if t.passed() {
            out.push_str("/>\n");
            continue;
        }
        let message = t
            .failures
            .first()
            .map(|f| f.message.as_str())
            .unwrap_or("failed");
        out.push_str(&format!(
            ">\n      <failure message=\"{}\">{}</failure>\n    </testcase>\n",
            xml(message),
            xml(&failure_details(sources, report, t, false))
        ));
    }
    out.push_str("  </testsuite>\n");
    out
}
