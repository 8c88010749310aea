//! Reading a demonstration directory for training: every `*.nsvdemo` file (the binary
//! format of [`crate::learn::demo`]), and for hand-made data `*.json` (one [`Episode`]) and
//! `*.jsonl` (one per line). Malformed files are errors; unsuccessful episodes are dropped
//! (counted in a note), inconsistent ones skipped with a warning.

use crate::learn::demo::{self, Episode};
use nsvla_compiler::diag::{Code, Diagnostic, Severity};
use std::path::{Path, PathBuf};

/// Reads every demonstration under `dir` (recursively, in path order): `*.nsvdemo` files
/// (the binary format `nsvlac demos` writes, [`crate::learn::demo`]), and for hand-made data also
/// `*.json` (one [`Episode`]) and `*.jsonl` (one per line); other JSON files (such as the
/// manifest `index.json`) are skipped. Malformed files are errors (E0906 for `.nsvdemo`,
/// E0953 for JSON); unsuccessful episodes are dropped.
pub fn load_demos(dir: &Path) -> Result<(Vec<Episode>, Vec<Diagnostic>), Diagnostic> {
    let mut files = Vec::new();
    collect_files(dir, &mut files).map_err(|e| {
        Diagnostic::new(
            Code::DemosMissing,
            format!(
                "cannot read the demonstration directory `{}`: {e}",
                dir.display()
            ),
        )
    })?;
    files.sort();
    let mut kept = Kept::default();
    for f in &files {
        let episodes = if f.extension().is_some_and(|e| e == demo::EXTENSION) {
            vec![demo::read(f)?]
        } else {
            read_json_episodes(f)?
        };
        for ep in episodes {
            kept.accept(ep, f);
        }
    }
    let Kept {
        episodes,
        mut warnings,
        unsuccessful,
    } = kept;
    if unsuccessful > 0 {
        warnings.push(
            Diagnostic::new(
                Code::DemosInvalid,
                format!("{unsuccessful} unsuccessful episode(s) skipped"),
            )
            .with_severity(Severity::Note),
        );
    }
    if episodes.is_empty() {
        return Err(Diagnostic::new(
            Code::DemosMissing,
            format!(
                "no successful demonstration episodes under `{}`",
                dir.display()
            ),
        )
        .with_help("record some with `nsvlac demos`"));
    }
    Ok((episodes, warnings))
}

/// The episodes of a `.json` (one episode; a file holding something else, such as a
/// manifest or a plan, gives none) or `.jsonl` file (one per non-empty line).
fn read_json_episodes(f: &Path) -> Result<Vec<Episode>, Diagnostic> {
    let text = std::fs::read_to_string(f).map_err(|e| {
        Diagnostic::new(Code::IoRead, format!("cannot read `{}`: {e}", f.display()))
    })?;
    let is_jsonl = f.extension().is_some_and(|e| e == "jsonl");
    let parse = |s: &str, line: usize| -> Result<Episode, Diagnostic> {
        serde_json::from_str::<Episode>(s).map_err(|e| {
            Diagnostic::new(
                Code::DemosInvalid,
                format!("`{}` is not a demonstration episode", f.display()),
            )
            .with_note(if is_jsonl {
                format!("line {line}: {e}")
            } else {
                e.to_string()
            })
            .with_help("demonstrations are written by `nsvlac demos`")
        })
    };
    if is_jsonl {
        return text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(i, line)| parse(line, i + 1))
            .collect();
    }
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        Diagnostic::new(
            Code::DemosInvalid,
            format!("`{}` is not valid JSON", f.display()),
        )
        .with_note(e.to_string())
    })?;
    if v.get("steps").is_none() || v.get("plan").is_none() {
        return Ok(Vec::new());
    }
    Ok(vec![parse(&text, 1)?])
}

/// The episodes kept so far, the warnings about skipped ones and the count of
/// unsuccessful ones.
#[derive(Default)]
struct Kept {
    episodes: Vec<Episode>,
    warnings: Vec<Diagnostic>,
    unsuccessful: usize,
}

impl Kept {
    /// Keeps a successful, well-formed episode; counts or warns about the others.
    fn accept(&mut self, ep: Episode, f: &Path) {
        if !ep.success {
            self.unsuccessful += 1;
            return;
        }
        if let Err(why) = check_episode(&ep) {
            self.warnings.push(
                Diagnostic::new(
                    Code::DemosInvalid,
                    format!(
                        "skipping episode {} / {} (seed {}) of `{}`: {why}",
                        ep.suite,
                        ep.task,
                        ep.seed,
                        f.display()
                    ),
                )
                .with_severity(Severity::Warning),
            );
            return;
        }
        self.episodes.push(ep);
    }
}

fn collect_files(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let p = e?.path();
        if p.is_dir() {
            collect_files(&p, out)?;
        } else if p
            .extension()
            .is_some_and(|e| e == "json" || e == "jsonl" || e == demo::EXTENSION)
        {
            out.push(p);
        }
    }
    Ok(())
}

fn check_episode(ep: &Episode) -> Result<(), String> {
    if ep.steps.is_empty() {
        return Err("no steps".into());
    }
    let m = ep.plan.steps.len();
    let mut prev = 0;
    for (i, s) in ep.steps.iter().enumerate() {
        if m > 0 && s.primitive >= m {
            return Err(format!(
                "step {i} has primitive {} but the plan has {m} steps",
                s.primitive
            ));
        }
        if s.primitive < prev {
            return Err(format!("the primitive index goes back at step {i}"));
        }
        prev = s.primitive;
        if s.action.iter().any(|a| !a.is_finite()) {
            return Err(format!("step {i} has a non-finite action"));
        }
    }
    Ok(())
}
