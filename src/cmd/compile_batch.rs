//! `nsvlac compile --batch FILE.jsonl`: many instructions, one JSON line out per line in.
//!
//! Each input line is `{"instruction": "...", "scene": "PATH"}` (`scene` optional: the
//! default scene; else a path to a `.bddl` or `.nsv` file, relative to the working
//! directory, as `--scene` takes it). Each output line, in input order, is exactly what `nsvlac
//! compile --format json [--scene PATH] INSTRUCTION` prints on stdout, compacted to one
//! line: the plan IR document, or `{"plan": null, "diagnostics": [...]}`. A line that is
//! not such an object, or names a scene that does not load, gets the second form with the
//! `E0001` (or the loader's) diagnostics. Each distinct scene is loaded and prepared once;
//! the lines are compiled on all cores (`nsvla_support::par::map` over contiguous chunks,
//! one session per chunk), so the output does not depend on the number of threads. The
//! declarations of a `.nsv` scene extend the vocabulary of the whole batch (as they would
//! extend one session), which a batch of LIBERO or stdlib-only scenes never notices.
//! Exit code: the worst of the lines (0 all compiled, 1 some line has errors, including a
//! line whose scene file cannot be read: that is the line's fault, not the batch's), 2 when
//! the batch file itself cannot be read.

use super::{exit_for, fail, Exit};
use nsvla_compiler::diag::{render, Code, Diagnostic, SourceId, Sources};
use nsvla_compiler::driver::{Compilation, PreparedScene, Session};
use nsvla_compiler::scene::Scene;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::Path;

/// One input line, as read.
enum Line {
    /// `(instruction, scene key)`; the key indexes the loaded scenes.
    Compile(String, Option<String>),
    /// The line is not a batch object: its diagnostic.
    Bad(Diagnostic),
}

/// A scene of the batch: loaded once, or the diagnostics of its failure.
enum Loaded {
    Scene(Box<Scene>),
    Failed(Vec<Diagnostic>),
}

pub fn run(path: &Path, jobs: usize) -> Exit {
    let text = match super::read_input(path) {
        Ok(t) => t,
        Err(d) => return fail(d),
    };
    let mut session = Session::new();
    let source = session
        .sources
        .add(path.display().to_string(), text.clone());
    let lines = read_lines(&text, source);
    // Every distinct scene, loaded once, in order of first use.
    let mut loaded: BTreeMap<Option<String>, Loaded> = BTreeMap::new();
    for line in &lines {
        if let Line::Compile(_, key) = line {
            if !loaded.contains_key(key) {
                let l = load(&mut session, key.as_deref());
                loaded.insert(key.clone(), l);
            }
        }
    }
    let prepared: BTreeMap<&Option<String>, PreparedScene> = loaded
        .iter()
        .filter_map(|(k, l)| match l {
            Loaded::Scene(s) => Some((k, session.prepare(s))),
            Loaded::Failed(_) => None,
        })
        .collect();
    // Contiguous chunks, a few per worker, each compiled by its own session.
    let jobs = jobs.max(1);
    let size = lines.len().div_ceil(jobs * 4).max(1);
    let chunks: Vec<&[Line]> = lines.chunks(size).collect();
    let base = &session;
    let outs: Vec<Vec<(String, Exit)>> = nsvla_support::par::map(jobs, &chunks, |chunk| {
        let mut s = base.clone();
        chunk
            .iter()
            .map(|line| one(&mut s, line, &loaded, &prepared))
            .collect()
    });
    let mut exit = Exit::Ok;
    let mut stdout = String::new();
    for (line, e) in outs.into_iter().flatten() {
        stdout.push_str(&line);
        stdout.push('\n');
        exit = exit.max(e);
    }
    print!("{stdout}");
    exit
}

/// The output line of one input line, and its exit code.
fn one(
    session: &mut Session,
    line: &Line,
    loaded: &BTreeMap<Option<String>, Loaded>,
    prepared: &BTreeMap<&Option<String>, PreparedScene>,
) -> (String, Exit) {
    match line {
        Line::Bad(d) => failure(std::slice::from_ref(d), &session.sources),
        Line::Compile(instruction, key) => match (prepared.get(key), loaded.get(key)) {
            (Some(p), _) => {
                let out = session.compile_in(instruction, p);
                compiled(&out, &session.sources)
            }
            (None, Some(Loaded::Failed(diags))) => failure(diags, &session.sources),
            _ => failure(&[], &session.sources),
        },
    }
}

/// What `compile --format json` prints for a compilation, on one line.
fn compiled(out: &Compilation, sources: &Sources) -> (String, Exit) {
    let exit = match line_exit(&out.diagnostics) {
        Exit::Ok if out.plan.is_none() => Exit::InputErrors,
        e => e,
    };
    match &out.plan {
        Some(plan) => (serde_json::to_string(plan).unwrap_or_default(), exit),
        None => (failure(&out.diagnostics, sources).0, exit),
    }
}

fn failure(diags: &[Diagnostic], sources: &Sources) -> (String, Exit) {
    let v = json!({"plan": null, "diagnostics": render::to_json(diags, sources)});
    let exit = match line_exit(diags) {
        Exit::Ok => Exit::InputErrors,
        e => e,
    };
    (v.to_string(), exit)
}

/// The exit code a line contributes: as `compile` would exit, except that an I/O error
/// (the line's scene file is missing) is bad input of that line (1), not of the batch (2).
fn line_exit(diags: &[Diagnostic]) -> Exit {
    match exit_for(diags) {
        Exit::Usage => Exit::InputErrors,
        e => e,
    }
}

/// A scene as `compile --scene` loads it (the default scene for `None`).
fn load(session: &mut Session, key: Option<&str>) -> Loaded {
    let Some(key) = key else {
        return Loaded::Scene(Box::new(session.default_scene()));
    };
    let (scene, diags) = session.load_scene(Path::new(key));
    match scene {
        Some(s) if !nsvla_compiler::diag::has_errors(&diags) => Loaded::Scene(Box::new(s)),
        _ => Loaded::Failed(diags),
    }
}

/// The lines of the batch file (blank lines skipped).
fn read_lines(text: &str, source: SourceId) -> Vec<Line> {
    let mut out = Vec::new();
    let mut at = 0;
    for raw in text.split_inclusive('\n') {
        let start = at;
        at += raw.len();
        let body = raw.trim_end_matches(['\n', '\r']);
        if body.trim().is_empty() {
            continue;
        }
        let span = start..start + body.len();
        let bad = |msg: String| {
            Line::Bad(
                Diagnostic::new(Code::IoRead, msg)
                    .at(source, span.clone(), "this line")
                    .with_help(r#"each line is {"instruction": "...", "scene": "PATH"} ("scene" optional)"#),
            )
        };
        let line = match serde_json::from_str::<Value>(body) {
            Err(e) => bad(format!("not a JSON object: {e}")),
            Ok(v) => match (v.get("instruction"), v.get("scene")) {
                (Some(Value::String(i)), None | Some(Value::Null)) => {
                    Line::Compile(i.clone(), None)
                }
                (Some(Value::String(i)), Some(Value::String(s))) => {
                    Line::Compile(i.clone(), Some(s.clone()))
                }
                (Some(Value::String(_)), Some(_)) => bad("`scene` is not a string".to_string()),
                _ => bad("the line has no string `instruction`".to_string()),
            },
        };
        out.push(line);
    }
    out
}
