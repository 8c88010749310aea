//! Task files: a BDDL scene compiled (by `nsvla_compiler::driver`) into a plan, with its
//! suite's episode horizon: the one suite loader. [`list`] finds the task files of a
//! path; [`load`] compiles one task and fails with its diagnostics (`nsvlac demos`,
//! `nsvlac bench expert`, tests); [`load_suite`] compiles every task of a suite and keeps
//! the ones whose instruction does not compile, with the reason (evaluation counts them
//! as failed).

use crate::run::episode::horizon_for_suite;
use nsvla_compiler::diag::{Code, Diagnostic, Severity, Sources};
use nsvla_compiler::driver::Session;
use nsvla_compiler::ir::Plan;
use nsvla_compiler::scene::model::Scene;
use std::path::{Path, PathBuf};

/// A compiled task.
#[derive(Clone, Debug)]
pub struct Task {
    pub path: PathBuf,
    /// The directory the file is in (`libero_spatial`, ...).
    pub suite: String,
    pub scene: Scene,
    pub plan: Plan,
    pub horizon: u32,
}

/// The suite of a task file: the name of its directory.
pub fn suite_of(path: &Path) -> String {
    path.parent()
        .and_then(|p| p.file_name())
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The task files of `path`: the file itself, or all `*.bddl` files under the directory
/// (recursively), sorted.
pub fn list(path: &Path) -> std::io::Result<Vec<PathBuf>> {
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    let dir = path;
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d)? {
            let p = e?.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "bddl") {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// One task of a suite, compiled.
#[derive(Clone, Debug)]
pub struct TaskSpec {
    pub suite: String,
    pub task: String,
    pub path: PathBuf,
    pub instruction: String,
    pub scene: Scene,
    /// `Err(message)` when the instruction did not compile.
    pub plan: Result<Plan, String>,
}

/// Loads and compiles every `.bddl` task under `dir`.
pub fn load_suite(dir: &Path) -> Result<Vec<TaskSpec>, Diagnostic> {
    let files = list(dir).map_err(|e| {
        Diagnostic::new(
            Code::EvalSuite,
            format!("cannot read the suite directory `{}`: {e}", dir.display()),
        )
    })?;
    if files.is_empty() {
        return Err(Diagnostic::new(
            Code::EvalSuite,
            format!("no `.bddl` task files under `{}`", dir.display()),
        )
        .with_help(
            "`--suite` takes a directory such as tests/libero or tests/libero/libero_goal",
        ));
    }
    let mut session = Session::new();
    let mut tasks = Vec::new();
    for path in files {
        let (scene, diags) = session.load_scene(&path);
        let Some(scene) = scene else {
            let first = diags
                .iter()
                .find(|d| d.is_error())
                .map(|d| format!("{}: {}", d.code, d.message))
                .unwrap_or_default();
            return Err(Diagnostic::new(
                Code::EvalSuite,
                format!("task file `{}` cannot be loaded", path.display()),
            )
            .with_note(first));
        };
        let suite = suite_of(&path);
        let task = path
            .file_stem()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let instruction = scene.language.clone().unwrap_or_default();
        let plan = compile_instruction(&mut session, &instruction, &scene);
        tasks.push(TaskSpec {
            suite,
            task,
            path,
            instruction,
            scene,
            plan,
        });
    }
    Ok(tasks)
}

/// Compiles `instruction` in `scene`: the plan, or the compiler's errors (`CODE: message`,
/// joined by `; `) when it refuses.
pub fn compile_instruction(
    session: &mut Session,
    instruction: &str,
    scene: &Scene,
) -> Result<Plan, String> {
    let c = session.compile(instruction, scene);
    match c.plan {
        Some(p) => Ok(p),
        None => Err(c
            .diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Error)
            .map(|d| format!("{}: {}", d.code, d.message))
            .collect::<Vec<_>>()
            .join("; ")),
    }
}

/// Load a task file and compile `instruction` (default: the file's own language) in it.
/// On failure, the diagnostics and the sources they point into.
pub fn load(path: &Path, instruction: Option<&str>) -> Result<Task, (Vec<Diagnostic>, Sources)> {
    let mut session = Session::new();
    let (scene, mut diags) = session.load_scene(path);
    let Some(scene) = scene else {
        return Err((diags, session.sources));
    };
    if nsvla_compiler::diag::has_errors(&diags) {
        return Err((diags, session.sources));
    }
    let text = instruction
        .map(str::to_string)
        .or_else(|| scene.language.clone())
        .unwrap_or_default();
    let out = session.compile(&text, &scene);
    diags.extend(out.diagnostics.iter().cloned());
    match out.plan {
        Some(plan) => {
            let suite = suite_of(path);
            Ok(Task {
                path: path.to_path_buf(),
                horizon: horizon_for_suite(&suite),
                suite,
                scene,
                plan,
            })
        }
        None => Err((diags, session.sources)),
    }
}

/// The scene `nsvlac bench sim` and the criterion bench time: a LIBERO-sized kitchen table
/// with the arm, a wooden cabinet and eight objects (bowls, plate, boxes, cans, a bottle).
pub fn bench_scene() -> Scene {
    use nsvla_compiler::scene::model::{Atom, Entity, EntityKind, Region};
    let ent = |name: &str, cat: &str, kind| Entity {
        name: name.into(),
        category: cat.into(),
        kind,
        span: None,
    };
    let region = |local: &str, r: [f64; 4], yaw: Option<[f64; 2]>| Region {
        name: format!("kitchen_table_{local}"),
        local: local.into(),
        target: "kitchen_table".into(),
        ranges: vec![r],
        yaw,
        span: None,
    };
    let objects = [
        (
            "akita_black_bowl_1",
            "akita_black_bowl",
            [-0.10, -0.02, -0.08, 0.00],
        ),
        (
            "akita_black_bowl_2",
            "akita_black_bowl",
            [-0.22, 0.20, -0.20, 0.22],
        ),
        ("plate_1", "plate", [0.04, 0.18, 0.06, 0.20]),
        ("cream_cheese_1", "cream_cheese", [-0.06, 0.12, -0.04, 0.14]),
        ("butter_1", "butter", [0.10, -0.05, 0.12, -0.03]),
        (
            "alphabet_soup_1",
            "alphabet_soup",
            [-0.25, -0.10, -0.23, -0.08],
        ),
        ("ketchup_1", "ketchup", [0.12, 0.05, 0.14, 0.07]),
        ("wine_bottle_1", "wine_bottle", [-0.30, 0.05, -0.28, 0.07]),
    ];
    let mut scene = Scene {
        id: "bench_kitchen".into(),
        fixtures: vec![
            ent("kitchen_table", "kitchen_table", EntityKind::Fixture),
            ent("wooden_cabinet_1", "wooden_cabinet", EntityKind::Fixture),
        ],
        objects: objects
            .iter()
            .map(|(n, c, _)| ent(n, c, EntityKind::Object))
            .collect(),
        ..Scene::default()
    };
    scene.regions.push(region(
        "cabinet_region",
        [0.02, -0.28, 0.04, -0.26],
        Some([std::f64::consts::PI, std::f64::consts::PI]),
    ));
    scene.init.push(Atom::new(
        "On",
        ["wooden_cabinet_1", "kitchen_table_cabinet_region"],
    ));
    for (n, _, r) in &objects {
        let local = format!("{n}_region");
        scene.regions.push(region(&local, *r, None));
        scene.init.push(Atom::new(
            "On",
            [n.to_string(), format!("kitchen_table_{local}")],
        ));
    }
    scene
        .goal
        .push(Atom::new("On", ["cream_cheese_1", "plate_1"]));
    scene.language = Some("put the cream cheese on the plate".into());
    scene
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_suite_is_diagnosed() {
        let e = load_suite(Path::new("/nonexistent/suite")).err().unwrap();
        assert_eq!(e.code, Code::EvalSuite);
    }
}
