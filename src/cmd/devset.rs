use super::output::{Body, Document};
use super::{fail, fail_with, read_input, Exit, Format};
use nsvla_compiler::devset::{self, CaseResult, LevelRow, Outcome};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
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

/// `nsvlac.devset/1`: the development set's score (task mode: `passed`, `total`,
/// `tasks`), or a language suite's (`--suite`: `suite`, `total`, `exact`, `refused`,
/// `wrong`, `levels`, `failures`).
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct Devset {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub passed: Option<usize>,
    pub total: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tasks: Option<Vec<DevTask>>,
    /// The suite file (`--suite`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub suite: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exact: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refused: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wrong: Option<usize>,
    /// One row per level, then the row over all levels (`level: null`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub levels: Option<Vec<LevelScore>>,
    /// Every line that is not an exact match.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failures: Option<Vec<SuiteFailure>>,
}

impl Body for Devset {
    const KIND: &'static str = "devset";
    const ABOUT: &'static str = "`nsvlac devset`: every development task compiled from its own instruction, or (`--suite`) a language suite scored by level.";
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct DevTask {
    pub task: String,
    pub instruction: String,
    pub passed: bool,
    pub ops: Vec<String>,
    pub expected_ops: Option<Vec<String>>,
    pub missing_goal: Vec<String>,
    pub errors: Vec<String>,
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct LevelScore {
    /// `null` for the row over all levels.
    pub level: Option<u8>,
    pub total: usize,
    pub exact: usize,
    pub refused: usize,
    pub wrong: usize,
    pub exact_pct: f64,
    pub refused_pct: f64,
    pub wrong_pct: f64,
    /// Refusal codes and the lines they refused, most frequent first.
    pub codes: serde_json::Map<String, serde_json::Value>,
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct SuiteFailure {
    pub id: String,
    pub level: u8,
    pub scene: String,
    pub instruction: String,
    /// `refused` or `wrong`.
    pub outcome: String,
    pub expected: Vec<String>,
    pub alternatives: Vec<Vec<String>>,
    pub got: Option<Vec<String>>,
    pub codes: Vec<String>,
    pub errors: Vec<String>,
}

pub fn run(args: Args) -> Exit {
    if let Some(suite) = &args.suite {
        return run_suite(suite, &args.root, args.failures, args.format);
    }
    if !args.dir.is_dir() {
        let d = Diagnostic::new(
            Code::IoRead,
            format!("`{}` is not a directory", args.dir.display()),
        );
        return fail::<Devset>(d, args.format);
    }
    let results = devset::run(&args.dir);
    let passed = results.iter().filter(|r| r.passed()).count();
    match args.format {
        Format::Json => {
            let tasks = results
                .iter()
                .map(|r| DevTask {
                    task: r.task.clone(),
                    instruction: r.instruction.clone(),
                    passed: r.passed(),
                    ops: r.ops.clone(),
                    expected_ops: r.expected_ops.clone(),
                    missing_goal: r.missing_goal.clone(),
                    errors: r.errors.clone(),
                })
                .collect();
            let body = Devset {
                passed: Some(passed),
                total: Some(results.len()),
                tasks: Some(tasks),
                ..Devset::default()
            };
            Document::new(passed == results.len(), &[], &Sources::new(), body).print();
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
            let fails = failing
                .iter()
                .map(|r| SuiteFailure {
                    id: r.case.id.clone(),
                    level: r.case.level,
                    scene: r.case.scene.clone(),
                    instruction: r.case.instruction.clone(),
                    outcome: serde_json::to_value(r.outcome)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default(),
                    expected: r.case.expect.clone(),
                    alternatives: r.case.alternatives.clone(),
                    got: r.got.clone(),
                    codes: r.codes.clone(),
                    errors: r.errors.clone(),
                })
                .collect();
            let all = table.last();
            let body = Devset {
                suite: Some(path.display().to_string()),
                total: all.map(|a| a.total),
                exact: all.map(|a| a.exact),
                refused: all.map(|a| a.refused),
                wrong: all.map(|a| a.wrong),
                levels: Some(table.iter().map(level_score).collect()),
                failures: Some(fails),
                ..Devset::default()
            };
            Document::new(failing.is_empty(), &[], &session.sources, body).print();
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

fn level_score(r: &LevelRow) -> LevelScore {
    LevelScore {
        level: r.level,
        total: r.total,
        exact: r.exact,
        refused: r.refused,
        wrong: r.wrong,
        exact_pct: r.percent(r.exact),
        refused_pct: r.percent(r.refused),
        wrong_pct: r.percent(r.wrong),
        codes: r
            .codes
            .iter()
            .map(|(c, n)| (c.clone(), serde_json::Value::from(*n)))
            .collect(),
    }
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

/// Report a suite that cannot be scored: diagnostics on stderr (text), or a failed
/// `nsvlac.devset/1` document naming the suite (JSON); exit 2.
fn suite_failure(path: &Path, diags: &[Diagnostic], session: &Session, format: Format) -> Exit {
    if format == Format::Text {
        fail_with::<Devset>(diags, &session.sources, format);
        return Exit::Usage;
    }
    let body = Devset {
        suite: Some(path.display().to_string()),
        ..Devset::default()
    };
    Document::new(false, diags, &session.sources, body).print();
    Exit::Usage
}
