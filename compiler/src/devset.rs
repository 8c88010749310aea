//! The development-set score, in two modes.
//!
//! **Task files** ([`run`]): every task file of a directory tree is compiled from its own
//! `(:language ...)` against its own scene, and passes when the compile succeeds, the
//! emitted document validates against the schema, its goal contains every atom of the
//! file's `(:goal ...)`, and (when an expectation file gives one) the op sequence matches.
//! `nsvlac devset [DIR]` prints the table; `compiler/tests/devset.rs` asserts it.
//!
//! **Language suites** ([`parse_suite`], [`run_suite`], [`level_table`]): a JSON-lines file
//! of instructions, one per line, `{"id", "scene", "level", "instruction", "expect"}` with
//! optional `"alternatives"` (other acceptable plans) and `"scene_goal"` (default `true`).
//! Each instruction is compiled against its scene exactly as `nsvlac compile --scene` does
//! (one session, each distinct scene prepared once), except that with `"scene_goal":
//! false` the scene file's own `(:goal ...)` is dropped first: the sentence is a task of its
//! own, not a rewrite of the file's. The plan is the IR's steps written `"op arg arg..."`
//! (arguments in parameter order, inserted steps included), and the line is
//! - **exact** when it equals `expect` or one of the `alternatives`,
//! - **refused** when the compile reports an error (its codes are counted),
//! - **wrong** when a plan came out but it is another one (or fails the schema).
//!
//! `nsvlac devset --suite FILE` prints the per-level table; the suites' own data checks are
//! in `compiler/tests/language_suites.rs`, the CLI contract in `tests/devset_cli.rs`.
//! A suite file that is not well-formed (bad JSON, a missing or unknown field, a level
//! outside 1..=5, an empty `expect`, a repeated id, a scene that does not load) is reported
//! with `E0001` diagnostics that point at the line, and nothing is scored.

use crate::diag::{has_errors, Code, Diagnostic, SourceId, Span};
use crate::driver::{PreparedScene, Session};
use crate::ir::schema::{validate, Form};
use crate::ir::Plan;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The outcome for one task file.
#[derive(Clone, Debug)]
pub struct TaskResult {
    /// Path relative to the scanned directory, e.g. `libero_10/KITCHEN_SCENE3_....bddl`.
    pub task: String,
    pub instruction: String,
    /// The IR's op sequence (empty when the compile failed).
    pub ops: Vec<String>,
    pub expected_ops: Option<Vec<String>>,
    /// Atoms of the file's goal that the IR goal lacks.
    pub missing_goal: Vec<String>,
    /// Error diagnostics (compile, schema), rendered as one line each.
    pub errors: Vec<String>,
}

impl TaskResult {
    pub fn passed(&self) -> bool {
        self.errors.is_empty()
            && self.missing_goal.is_empty()
            && self.expected_ops.as_ref().is_none_or(|e| e == &self.ops)
    }
}

/// All `.bddl` files under `dir`, sorted.
pub fn task_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "bddl") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Expected op sequences from `EXPECTED_OPS.tsv` in `dir` (`task<TAB>op op ...`), if present.
pub fn expected_ops(dir: &Path) -> BTreeMap<String, Vec<String>> {
    let Ok(text) = std::fs::read_to_string(dir.join("EXPECTED_OPS.tsv")) else {
        return BTreeMap::new();
    };
    text.lines()
        .filter_map(|l| l.split_once('\t'))
        .map(|(t, ops)| {
            (
                t.to_string(),
                ops.split_whitespace().map(str::to_string).collect(),
            )
        })
        .collect()
}

fn one_line(d: &Diagnostic) -> String {
    format!("{}: {}", d.code, d.message)
}

/// Score every task under `dir`.
pub fn run(dir: &Path) -> Vec<TaskResult> {
    let expected = expected_ops(dir);
    task_files(dir)
        .into_iter()
        .map(|path| {
            let task = path
                .strip_prefix(dir)
                .unwrap_or(&path)
                .to_string_lossy()
                .replace('\\', "/");
            let mut session = Session::new();
            let mut r = TaskResult {
                expected_ops: expected.get(&task).cloned(),
                task,
                instruction: String::new(),
                ops: vec![],
                missing_goal: vec![],
                errors: vec![],
            };
            let (scene, diags) = session.load_scene(&path);
            r.errors
                .extend(diags.iter().filter(|d| d.is_error()).map(one_line));
            let Some(scene) = scene.filter(|_| !has_errors(&diags)) else {
                return r;
            };
            let Some(instruction) = scene.language.clone() else {
                r.errors.push("the task file has no (:language ...)".into());
                return r;
            };
            r.instruction = instruction.clone();
            let out = session.compile(&instruction, &scene);
            r.errors.extend(
                out.diagnostics
                    .iter()
                    .filter(|d| d.is_error())
                    .map(one_line),
            );
            if let Some(plan) = &out.plan {
                r.ops = plan.steps.iter().map(|s| s.op.clone()).collect();
                let value = serde_json::to_value(plan).unwrap_or_default();
                r.errors.extend(
                    validate(&value, Form::Document)
                        .into_iter()
                        .map(|e| format!("schema: {} at {}", e.message, e.pointer)),
                );
                r.missing_goal = scene
                    .goal
                    .iter()
                    .map(|a| a.to_string())
                    .filter(|a| !plan.goal.contains(a))
                    .collect();
            }
            r
        })
        .collect()
}

// ---- Language suites ------------------------------------------------------------------

/// The levels of a language suite: 1 = a word changed ... 5 = indirect, descriptive,
/// multi-sentence (tests/language/README.md).
pub const LEVELS: std::ops::RangeInclusive<u8> = 1..=5;

/// One line of a language suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteCase {
    /// Unique within the suite.
    pub id: String,
    /// The scene file (BDDL or `.nsv`), relative to the suite's root (the repository root).
    pub scene: String,
    /// 1..=5.
    pub level: u8,
    pub instruction: String,
    /// The expected grounded plan: one `"op arg arg..."` per step, in the IR's order.
    pub expect: Vec<String>,
    /// Other plans that are just as right (rare: an order the sentence leaves open).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub alternatives: Vec<Vec<String>>,
    /// Whether the scene file's own goal completes the plan (as `nsvlac compile --scene`
    /// does). `false` for sentences that are tasks of their own in a shared scene.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub scene_goal: bool,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

impl SuiteCase {
    /// Does `plan` (steps written as in `expect`) match this case?
    pub fn accepts(&self, plan: &[String]) -> bool {
        self.expect == plan || self.alternatives.iter().any(|a| a == plan)
    }
}

fn suite_error(source: SourceId, span: Span, message: String, label: &str) -> Diagnostic {
    Diagnostic::new(Code::IoRead, message).at(source, span, label)
}

/// Parse a suite's text (registered as `source`, so diagnostics point into it): every
/// non-blank line is one [`SuiteCase`], returned with the byte span of its line. Every
/// problem is reported, each at its line; the cases of bad lines are left out.
pub fn parse_suite(text: &str, source: SourceId) -> (Vec<(SuiteCase, Span)>, Vec<Diagnostic>) {
    let mut cases: Vec<(SuiteCase, Span)> = Vec::new();
    let mut diags = Vec::new();
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut start = 0;
    for (n, raw) in text.split_inclusive('\n').enumerate() {
        let line = raw.trim_end_matches(['\n', '\r']);
        let span = start..start + line.len();
        start += raw.len();
        if line.trim().is_empty() {
            continue;
        }
        let number = n + 1;
        let case: SuiteCase = match serde_json::from_str(line) {
            Ok(c) => c,
            Err(e) => {
                diags.push(suite_error(
                    source,
                    span,
                    format!("line {number} is not a suite case: {e}"),
                    "this line",
                ));
                continue;
            }
        };
        let mut ok = true;
        if !LEVELS.contains(&case.level) {
            diags.push(suite_error(
                source,
                span.clone(),
                format!("line {number}: level {} is not one of 1..=5", case.level),
                "this line",
            ));
            ok = false;
        }
        if case.expect.is_empty() || case.expect.iter().any(|s| s.trim().is_empty()) {
            diags.push(suite_error(
                source,
                span.clone(),
                format!("line {number}: `expect` must list at least one step, none of them empty"),
                "this line",
            ));
            ok = false;
        }
        if let Some(first) = seen.get(&case.id) {
            diags.push(suite_error(
                source,
                span.clone(),
                format!(
                    "line {number}: id `{}` is already used on line {first}",
                    case.id
                ),
                "repeated id",
            ));
            ok = false;
        } else {
            seen.insert(case.id.clone(), number);
        }
        if ok {
            cases.push((case, span));
        }
    }
    (cases, diags)
}

/// The steps of a plan as a suite writes them: `"op arg arg..."`, arguments in the IR's
/// (parameter) order.
pub fn plan_steps(plan: &Plan) -> Vec<String> {
    plan.steps
        .iter()
        .map(|s| {
            let mut out = s.op.clone();
            for v in s.args.values() {
                out.push(' ');
                match v.as_str() {
                    Some(t) => out.push_str(t),
                    None => out.push_str(&v.to_string()),
                }
            }
            out
        })
        .collect()
}

/// How a suite line fared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Exact,
    Refused,
    Wrong,
}

/// The result of one suite line.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub case: SuiteCase,
    pub outcome: Outcome,
    /// The plan the compiler produced (`None` when it refused).
    pub got: Option<Vec<String>>,
    /// The distinct codes of the error diagnostics, in order of first appearance.
    pub codes: Vec<String>,
    /// Error diagnostics (and schema violations), one line each.
    pub errors: Vec<String>,
}

/// Compile every case against its scene (`root` joined with the case's `scene`). The
/// scenes are loaded first, each once; a scene that does not load is an error of the
/// suite (reported at the first line naming it, with the loader's own diagnostics after
/// it), and then nothing is scored. `spans` (parallel to `cases`, may be empty) locate the
/// lines in `source`.
pub fn run_suite(
    cases: &[SuiteCase],
    spans: &[Span],
    source: SourceId,
    root: &Path,
    session: &mut Session,
) -> Result<Vec<CaseResult>, Vec<Diagnostic>> {
    // Each file is loaded once; each (file, scene_goal) pair gets its own scene.
    let mut loaded: BTreeMap<String, Option<Scene>> = BTreeMap::new();
    let mut scenes: BTreeMap<(String, bool), Scene> = BTreeMap::new();
    let mut errors = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        let scene = loaded.entry(c.scene.clone()).or_insert_with(|| {
            let (scene, diags) = session.load_scene(&root.join(&c.scene));
            if let Some(s) = scene.filter(|_| !has_errors(&diags)) {
                return Some(s);
            }
            let mut d = Diagnostic::new(
                Code::IoRead,
                format!("scene `{}` of case `{}` does not load", c.scene, c.id),
            )
            .with_note(format!("scene paths are relative to `{}`", root.display()));
            if let Some(span) = spans.get(i) {
                d = d.at(source, span.clone(), "this line");
            }
            errors.push(d);
            errors.extend(diags.into_iter().filter(|d| d.is_error()));
            None
        });
        let Some(scene) = scene else { continue };
        scenes
            .entry((c.scene.clone(), c.scene_goal))
            .or_insert_with(|| {
                let mut s = scene.clone();
                if !c.scene_goal {
                    s.goal.clear();
                    s.goal_spans.clear();
                }
                s
            });
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let prepared: BTreeMap<&(String, bool), PreparedScene> = scenes
        .iter()
        .map(|(k, s)| (k, session.prepare(s)))
        .collect();
    Ok(cases
        .iter()
        .map(|c| {
            let p = &prepared[&(c.scene.clone(), c.scene_goal)];
            score(c, session, p)
        })
        .collect())
}

fn score(case: &SuiteCase, session: &mut Session, prepared: &PreparedScene) -> CaseResult {
    let out = session.compile_in(&case.instruction, prepared);
    let mut codes: Vec<String> = Vec::new();
    let mut errors = Vec::new();
    for d in out.diagnostics.iter().filter(|d| d.is_error()) {
        let code = d.code.as_str().to_string();
        if !codes.contains(&code) {
            codes.push(code);
        }
        errors.push(one_line(d));
    }
    let Some(plan) = &out.plan else {
        return CaseResult {
            case: case.clone(),
            outcome: Outcome::Refused,
            got: None,
            codes,
            errors,
        };
    };
    let got = plan_steps(plan);
    let value = serde_json::to_value(plan).unwrap_or_default();
    errors.extend(
        validate(&value, Form::Document)
            .into_iter()
            .map(|e| format!("schema: {} at {}", e.message, e.pointer)),
    );
    let outcome = if errors.is_empty() && case.accepts(&got) {
        Outcome::Exact
    } else {
        Outcome::Wrong
    };
    CaseResult {
        case: case.clone(),
        outcome,
        got: Some(got),
        codes,
        errors,
    }
}

/// One row of the per-level table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LevelRow {
    /// `None` for the row over all levels.
    pub level: Option<u8>,
    pub total: usize,
    pub exact: usize,
    pub refused: usize,
    pub wrong: usize,
    /// Error codes of the refused lines, each counted once per line, most frequent first
    /// (ties by code).
    pub codes: Vec<(String, usize)>,
}

impl LevelRow {
    /// `part` as a percentage of the row's lines (0 for an empty row).
    pub fn percent(&self, part: usize) -> f64 {
        if self.total == 0 {
            0.0
        } else {
            100.0 * part as f64 / self.total as f64
        }
    }
}

fn row(level: Option<u8>, results: &[&CaseResult]) -> LevelRow {
    let count = |o: Outcome| results.iter().filter(|r| r.outcome == o).count();
    let mut codes: BTreeMap<&str, usize> = BTreeMap::new();
    for r in results.iter().filter(|r| r.outcome == Outcome::Refused) {
        for c in &r.codes {
            *codes.entry(c).or_default() += 1;
        }
    }
    let mut codes: Vec<(String, usize)> =
        codes.into_iter().map(|(c, n)| (c.to_string(), n)).collect();
    codes.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    LevelRow {
        level,
        total: results.len(),
        exact: count(Outcome::Exact),
        refused: count(Outcome::Refused),
        wrong: count(Outcome::Wrong),
        codes,
    }
}

/// One row per level that has lines (ascending), then the row over all lines.
pub fn level_table(results: &[CaseResult]) -> Vec<LevelRow> {
    let levels: BTreeSet<u8> = results.iter().map(|r| r.case.level).collect();
    let mut rows: Vec<LevelRow> = levels
        .into_iter()
        .map(|l| {
            let at: Vec<&CaseResult> = results.iter().filter(|r| r.case.level == l).collect();
            row(Some(l), &at)
        })
        .collect();
    let all: Vec<&CaseResult> = results.iter().collect();
    rows.push(row(None, &all));
    rows
}
