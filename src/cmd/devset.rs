use super::{eprint_diagnostics, print_json, read_input, Exit, Format};
use nsvla_compiler::devset::{self, CaseResult, LevelRow, Outcome};
use nsvla_compiler::diag::{render, Diagnostic};
use nsvla_compiler::driver::Session;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// Directory of task files (searched recursively for .bddl; an EXPECTED_OPS.tsv in it
    /// gives expected op sequences)
    #[arg(default_value = "tests/libero")]
    pub dir: PathBuf,
    /// Score a language suite instead: a JSON-lines file of {id, scene, level, instruction,
    /// expect} (tests/language/README.md); prints the per-level table
    #[arg(long, value_name = "FILE")]
    pub suite: Option<PathBuf>,
    /// With --suite: the directory the suite's scene paths are relative to
    #[arg(long, value_name = "DIR", default_value = ".", requires = "suite")]
    pub root: PathBuf,
    /// With --suite and text output: also list every line that does not match
    #[arg(long, requires = "suite")]
    pub failures: bool,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(args: Args) -> Exit {
    if let Some(suite) = &args.suite {
        return run_suite(suite, &args.root, args.failures, args.format);
    }
    if !args.dir.is_dir() {
        eprintln!("error[E0001]: `{}` is not a directory", args.dir.display());
        return Exit::Usage;
    }
    let results = devset::run(&args.dir);
    let passed = results.iter().filter(|r| r.passed()).count();
    match args.format {
        Format::Json => {
            let rows: Vec<_> = results
                .iter()
                .map(|r| {
                    serde_json::json!({"task": r.task, "instruction": r.instruction, "passed": r.passed(),
                        "ops": r.ops, "expected_ops": r.expected_ops, "missing_goal": r.missing_goal, "errors": r.errors})
                })
                .collect();
            let v = serde_json::json!({"passed": passed, "total": results.len(), "tasks": rows});
            print_json(&v);
        }
        Format::Text => {
            for r in &results {
                let mark = if r.passed() { "ok  " } else { "FAIL" };
                println!("{mark} {:<100} {}", r.task, r.ops.join(" "));
                if let Some(e) = r.expected_ops.as_ref().filter(|e| **e != r.ops) {
                    println!("       expected ops: {}", e.join(" "));
                }
                for m in &r.missing_goal {
                    println!("       goal lacks {m}");
                }
                for e in &r.errors {
                    println!("       {e}");
                }
            }
            println!("development set: {passed}/{} tasks pass", results.len());
        }
    }
    if passed == results.len() {
        Exit::Ok
    } else {
        Exit::InputErrors
    }
}

/// `--suite FILE` (`-` reads standard input): score every line; exit 0 when every line is an exact match, 1 when some
/// line is not, 2 when the file cannot be read or is not a well-formed suite (nothing is
/// scored then).
fn run_suite(path: &Path, root: &Path, failures: bool, format: Format) -> Exit {
    let mut session = Session::new();
    session.set_route(super::semantic::route_state());
    let text = match read_input(path) {
        Ok(t) => t,
        Err(d) => return suite_failure(path, &[d], &session, format),
    };
    let source = session
        .sources
        .add(path.display().to_string(), text.clone());
    let (parsed, diags) = devset::parse_suite(&text, source);
    if !diags.is_empty() {
        return suite_failure(path, &diags, &session, format);
    }
    let (cases, spans): (Vec<_>, Vec<_>) = parsed.into_iter().unzip();
    let results = match devset::run_suite(&cases, &spans, source, root, &mut session) {
        Ok(r) => r,
        Err(diags) => return suite_failure(path, &diags, &session, format),
    };
    let table = devset::level_table(&results);
    let failing: Vec<&CaseResult> = results
        .iter()
        .filter(|r| r.outcome != Outcome::Exact)
        .collect();
    match format {
        Format::Json => {
            let levels: Vec<_> = table.iter().map(level_json).collect();
            let fails: Vec<_> = failing
                .iter()
                .map(|r| {
                    serde_json::json!({"id": r.case.id, "level": r.case.level, "scene": r.case.scene,
                        "instruction": r.case.instruction, "outcome": r.outcome,
                        "expected": r.case.expect, "alternatives": r.case.alternatives,
                        "got": r.got, "codes": r.codes, "errors": r.errors})
                })
                .collect();
            let all = table.last().map(level_json);
            print_json(&serde_json::json!({"suite": path.display().to_string(),
                "total": all.as_ref().map(|a| a["total"].clone()),
                "exact": all.as_ref().map(|a| a["exact"].clone()),
                "refused": all.as_ref().map(|a| a["refused"].clone()),
                "wrong": all.as_ref().map(|a| a["wrong"].clone()),
                "levels": levels, "failures": fails}));
        }
        Format::Text => {
            if failures {
                for r in &failing {
                    print_failing(r);
                }
            }
            println!("suite {}: {} lines", path.display(), results.len());
            print_table(&table);
        }
    }
    if failing.is_empty() {
        Exit::Ok
    } else {
        Exit::InputErrors
    }
}

fn level_json(r: &LevelRow) -> serde_json::Value {
    let codes: serde_json::Map<String, serde_json::Value> = r
        .codes
        .iter()
        .map(|(c, n)| (c.clone(), serde_json::Value::from(*n)))
        .collect();
    serde_json::json!({"level": r.level, "total": r.total, "exact": r.exact,
        "refused": r.refused, "wrong": r.wrong,
        "exact_pct": r.percent(r.exact), "refused_pct": r.percent(r.refused),
        "wrong_pct": r.percent(r.wrong), "codes": codes})
}

/// How many refusal codes a table row names.
const TOP_CODES: usize = 4;

fn print_table(table: &[LevelRow]) {
    println!(
        "{:<6} {:>5} {:>7} {:>8} {:>7}  top refusal codes (lines)",
        "level", "lines", "exact", "refused", "wrong"
    );
    for r in table {
        let level = r.level.map_or("all".to_string(), |l| l.to_string());
        let codes: Vec<String> = r
            .codes
            .iter()
            .take(TOP_CODES)
            .map(|(c, n)| format!("{c} {n}"))
            .collect();
        println!(
            "{:<6} {:>5} {:>6.1}% {:>7.1}% {:>6.1}%  {}",
            level,
            r.total,
            r.percent(r.exact),
            r.percent(r.refused),
            r.percent(r.wrong),
            codes.join(", ")
        );
    }
}

fn print_failing(r: &CaseResult) {
    let mark = match r.outcome {
        Outcome::Exact => "ok",
        Outcome::Refused => "REFUSED",
        Outcome::Wrong => "WRONG",
    };
    println!(
        "{mark} {} [level {}] {}",
        r.case.id, r.case.level, r.case.instruction
    );
    println!("       expected: {}", r.case.expect.join("; "));
    if let Some(got) = &r.got {
        println!("       got:      {}", got.join("; "));
    }
    for e in &r.errors {
        println!("       {e}");
    }
}

/// Report a suite that cannot be scored: diagnostics on stderr (text), or
/// `{"suite", "diagnostics"}` on stdout (JSON); exit 2.
fn suite_failure(path: &Path, diags: &[Diagnostic], session: &Session, format: Format) -> Exit {
    match format {
        Format::Text => eprint_diagnostics(diags, &session.sources),
        Format::Json => print_json(&serde_json::json!({"suite": path.display().to_string(),
            "diagnostics": render::to_json(diags, &session.sources)})),
    }
    Exit::Usage
}
