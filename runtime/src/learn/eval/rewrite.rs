//! Instruction rewrites for the `language` perturbation: the project's paraphrase suite
//! (`tests/language/libero_paraphrase.jsonl`, lines `{"id", "scene", "level",
//! "instruction", ...}`, two rewrites per development task and level 1-5).
//!
//! - A task's rewrites are the lines whose `scene` names its file (by suite directory and
//!   file name), at the requested level, in file order; episode `j` runs rewrite
//!   `j mod n`.
//! - Each rewrite is compiled by the real compiler against the task's scene; one the
//!   compiler refuses is kept with its errors: its episodes are failures (cause
//!   `compile_error`), reported as such.
//! - A task with no rewrite at the level is an `E0961` error (nothing is run): a suite the
//!   file does not cover cannot be measured on instruction rewrites.

use crate::run::tasks::{compile_instruction, TaskSpec};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::driver::Session;
use nsvla_compiler::ir::Plan;
use std::path::Path;

/// One rewrite of a task's instruction, compiled.
#[derive(Clone, Debug)]
pub struct Rewrite {
    pub id: String,
    pub instruction: String,
    pub plan: Result<Plan, String>,
}

/// Per task (in the order of the tasks), its rewrites at one level.
#[derive(Clone, Debug)]
pub struct Rewrites {
    pub level: u8,
    pub per_task: Vec<Vec<Rewrite>>,
}

impl Rewrites {
    /// The rewrite episode `j` of task `t` runs.
    pub fn pick(&self, t: usize, j: usize) -> &Rewrite {
        let r = &self.per_task[t];
        &r[j % r.len()]
    }
}

#[derive(serde::Deserialize)]
struct Line {
    id: String,
    scene: String,
    level: u8,
    instruction: String,
}

/// `suite/file` of a path (the key tasks and lines are matched by).
fn key(path: &Path) -> String {
    let file = path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!("{}/{file}", crate::run::tasks::suite_of(path))
}

/// Reads `file` and compiles the rewrites of every task at paraphrase level `level`.
pub fn load(file: &Path, tasks: &[TaskSpec], level: u8) -> Result<Rewrites, Diagnostic> {
    let err = |msg: String| Diagnostic::new(Code::EvalPerturb, msg);
    let text = std::fs::read_to_string(file).map_err(|e| {
        err(format!(
            "cannot read the rewrites file `{}`: {e}",
            file.display()
        ))
        .with_help("`--paraphrases FILE` names it (default tests/language/libero_paraphrase.jsonl)")
    })?;
    let mut lines = Vec::new();
    for (n, l) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let line: Line = serde_json::from_str(l)
            .map_err(|e| err(format!("`{}` line {}: {e}", file.display(), n + 1)))?;
        lines.push(line);
    }
    let mut session = Session::new();
    let mut per_task = Vec::with_capacity(tasks.len());
    for t in tasks {
        let k = key(&t.path);
        let mine: Vec<Rewrite> = lines
            .iter()
            .filter(|l| l.level == level && key(Path::new(&l.scene)) == k)
            .map(|l| Rewrite {
                id: l.id.clone(),
                instruction: l.instruction.clone(),
                plan: compile_instruction(&mut session, &l.instruction, &t.scene),
            })
            .collect();
        if mine.is_empty() {
            return Err(err(format!(
                "`{}` has no rewrite of task `{k}` at paraphrase level {level}",
                file.display()
            ))
            .with_help("the language perturbation needs a rewrite of every task of the suite"));
        }
        per_task.push(mine);
    }
    Ok(Rewrites { level, per_task })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn repo(rel: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
    }

    #[test]
    fn every_development_task_has_two_rewrites_per_level_and_refusals_are_kept() {
        let tasks = crate::run::tasks::load_suite(&repo("tests/libero/libero_goal")).unwrap();
        let file = repo("tests/language/libero_paraphrase.jsonl");
        let r = load(&file, &tasks, 5).unwrap();
        assert_eq!(r.per_task.len(), tasks.len());
        assert!(r.per_task.iter().all(|v| v.len() == 2));
        assert_ne!(r.pick(0, 0).id, r.pick(0, 1).id);
        assert_eq!(r.pick(0, 0).id, r.pick(0, 2).id);
        // Level 5 is the hardest: the compiler refuses some (kept, with their errors).
        assert!(r.per_task.iter().flatten().any(|w| w.plan.is_err()));
    }

    #[test]
    fn a_task_the_file_does_not_cover_is_an_error() {
        let tasks = crate::run::tasks::load_suite(&repo("tests/libero/libero_goal")).unwrap();
        let scratch =
            std::env::temp_dir().join(format!("nsvla-rewrite-{}.jsonl", std::process::id()));
        std::fs::write(&scratch, "").unwrap();
        let d = load(&scratch, &tasks, 1).unwrap_err();
        assert_eq!(d.code, Code::EvalPerturb);
        assert!(d.message.contains("no rewrite"), "{}", d.message);
        let _ = std::fs::remove_file(scratch);
    }
}
