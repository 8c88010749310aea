//! The development-set score: every task file of a directory tree is compiled from its own
//! `(:language ...)` against its own scene, and passes when the compile succeeds, the
//! emitted document validates against the schema, its goal contains every atom of the
//! file's `(:goal ...)`, and (when an expectation file gives one) the op sequence matches.
//!
//! `nsvlac devset [DIR]` prints the table; `compiler/tests/devset.rs` asserts it.

use crate::diag::{has_errors, Diagnostic};
use crate::driver::Session;
use crate::ir::schema::{validate, Form};
use std::collections::BTreeMap;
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
