//! Data safety under a kill (issue #17, item 5 and its fault tests): `demos`, `train` and
//! `fmt` are aborted at every write point in turn (the debug-build failpoint
//! `NSVLA_CRASH_AT=N` of `nsvla_support::fs::failpoint`: the N-th write point aborts the
//! process, no destructor runs), and each time the directory holds either the old state or
//! a committed new one, and resuming gives the uninterrupted run's bytes. Also: a finished
//! run or set is not overwritten without `--force` (E0960), and a damaged set is refused on
//! `--resume` and by `train --demos` (E0959).
//!
//! The failpoints are compiled into debug builds only, so these tests are too.
#![cfg(debug_assertions)]

use nsvla_support::unit;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn nsvlac(args: &[&str], crash_at: Option<usize>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_nsvlac"));
    c.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    match crash_at {
        Some(n) => c.env("NSVLA_CRASH_AT", n.to_string()),
        None => c.env_remove("NSVLA_CRASH_AT"),
    };
    c.output().expect("nsvlac runs")
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "nsvlac failed ({:?}):\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Whether the run was stopped by the injected crash (else it must have finished).
fn crashed(o: &Output) -> bool {
    let err = String::from_utf8_lossy(&o.stderr);
    if err.contains("crash injected at write point") {
        assert!(!o.status.success());
        return true;
    }
    ok(o);
    false
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nsvla_faults_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every file of a directory (not recursing), name -> bytes.
fn snapshot(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for (name, bytes) in snapshot(from) {
        std::fs::write(to.join(name), bytes).unwrap();
    }
}

/// After a crash: finish or roll back the interrupted commit, check the set is whole.
fn recovered(dir: &Path) -> unit::Manifest {
    unit::recover(dir).unwrap();
    assert!(!dir.join(unit::STAGING).exists());
    unit::verify(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
}

const SCENES: &str = "tests/libero/libero_spatial";
const FILTER: &str = "from_table_center";

fn demos(out: &Path, per_task: &str, seed: &str, force: bool, crash: Option<usize>) -> Output {
    let mut args = vec![
        "demos",
        "--scenes",
        SCENES,
        "--filter",
        FILTER,
        "--per-task",
        per_task,
        "--seed",
        seed,
        "--jobs",
        "1",
        "--out",
        s(out),
    ];
    if force {
        args.push("--force");
    }
    nsvlac(&args, crash)
}

#[test]
fn a_demonstration_set_killed_at_any_write_is_the_old_set_or_the_new_one() {
    let dir = tmp("demos");
    let (old, new) = (dir.join("old"), dir.join("new"));
    ok(&demos(&old, "1", "7", false, None));
    ok(&demos(&new, "2", "0", false, None));
    let (old_files, new_files) = (snapshot(&old), snapshot(&new));
    assert_ne!(old_files, new_files);
    // A finished set is not replaced without --force.
    let o = demos(&old, "2", "0", false, None);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("[E0960]"));
    assert_eq!(snapshot(&old), old_files);
    let work = dir.join("work");
    let mut points = 0;
    for n in 1.. {
        assert!(n < 100, "demos never finished");
        copy_dir(&old, &work);
        if !crashed(&demos(&work, "2", "0", true, Some(n))) {
            break;
        }
        points += 1;
        recovered(&work);
        let now = snapshot(&work);
        assert!(
            now == old_files || now == new_files,
            "after a crash at write point {n}: neither the old set nor the new one: {:?}",
            now.keys().collect::<Vec<_>>()
        );
    }
    println!("demos: killed at each of {points} write points");
    assert!(points >= 4, "only {points} write points");
    assert_eq!(snapshot(&work), new_files);
    // A set with a changed member is refused by its reader.
    let member = new_files.keys().find(|n| n.ends_with(".nsvdemo")).unwrap();
    std::fs::remove_file(work.join(member)).unwrap();
    let o = nsvlac(
        &["train", "--demos", s(&work), "--out", s(&dir.join("p"))],
        None,
    );
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("[E0959]") && err.contains("is missing"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two periods of a tiny network: the pipeline's data safety, not the policy, is tested.
const TINY: &str = r#"{
  "arch": {"horizon": 4, "top_k": 3, "flat_k": 3, "d_embed": 16, "solver_hidden": 16,
           "solver_blocks": 1, "cls_hidden": 8},
  "epochs": 2, "eval_every": 1, "batch_size": 64, "lr": 0.003
}"#;

fn train(
    demos: &Path,
    out: &Path,
    cfg: &Path,
    seed: &str,
    extra: &[&str],
    crash: Option<usize>,
) -> Output {
    let mut args = vec![
        "train",
        "--demos",
        s(demos),
        "--out",
        s(out),
        "--config",
        s(cfg),
        "--seed",
        seed,
        "--threads",
        "1",
    ];
    args.extend_from_slice(extra);
    nsvlac(&args, crash)
}

/// The files of a run that must be bit-for-bit those of the uninterrupted run (the log
/// holds wall times: compared without them, and so the manifest, which hashes it, is left
/// out).
fn run_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = snapshot(dir)
        .into_iter()
        .filter(|(n, _)| n != "train_log.jsonl" && n != unit::MANIFEST)
        .collect();
    let log = std::fs::read_to_string(dir.join("train_log.jsonl")).unwrap();
    let timeless: Vec<serde_json::Value> = log
        .lines()
        .map(|l| {
            let mut j: serde_json::Value = serde_json::from_str(l).unwrap();
            j["elapsed_s"] = serde_json::Value::Null;
            j
        })
        .collect();
    v.push(("log".into(), serde_json::to_vec(&timeless).unwrap()));
    v
}

#[test]
fn a_training_run_killed_at_any_write_resumes_to_the_uninterrupted_bytes() {
    let dir = tmp("train");
    let demos_dir = dir.join("demos");
    ok(&demos(&demos_dir, "1", "0", false, None));
    let cfg = dir.join("tiny.json");
    std::fs::write(&cfg, TINY).unwrap();
    let (old, reference) = (dir.join("old"), dir.join("ref"));
    ok(&train(&demos_dir, &old, &cfg, "1", &[], None));
    ok(&train(&demos_dir, &reference, &cfg, "3", &[], None));
    let old_files = snapshot(&old);
    let want = run_bytes(&reference);
    // A finished run is not overwritten by a fresh one without --force.
    let o = train(&demos_dir, &old, &cfg, "3", &[], None);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("[E0960]"));
    assert_eq!(snapshot(&old), old_files);
    let work = dir.join("work");
    let (mut points, mut resumed) = (0, 0);
    for n in 1.. {
        assert!(n < 200, "train never finished");
        copy_dir(&old, &work);
        if !crashed(&train(&demos_dir, &work, &cfg, "3", &["--force"], Some(n))) {
            break;
        }
        points += 1;
        recovered(&work);
        if snapshot(&work) == old_files {
            // Killed before the first commit: the old run is intact; start again.
            ok(&train(&demos_dir, &work, &cfg, "3", &["--force"], None));
        } else {
            // A committed period of the new run: resume it.
            ok(&train(&demos_dir, &work, &cfg, "3", &["--resume"], None));
            resumed += 1;
        }
        assert!(
            run_bytes(&work) == want,
            "killed at write point {n}: the resumed run differs from the uninterrupted one"
        );
    }
    assert!(
        points >= 10 && resumed >= 4,
        "{points} points, {resumed} resumed"
    );
    assert_eq!(run_bytes(&work), want);
    // A resumable set missing a member is refused on --resume, and left as it is.
    std::fs::remove_file(work.join("optim.safetensors")).unwrap();
    let o = train(
        &demos_dir,
        &work,
        &cfg,
        "3",
        &["--resume", "--epochs", "3"],
        None,
    );
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("[E0959]") && err.contains("optim.safetensors"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fmt_killed_at_any_write_leaves_each_file_as_it_was_or_formatted() {
    let dir = tmp("fmt");
    let src = dir.join("src");
    std::fs::create_dir_all(&src).unwrap();
    let files = [
        ("a.nsv", "plan  a  {\n  pick(mug_1)\n}\n"),
        ("b.nsv", "plan b{pick(mug_1)\n}\n"),
        ("c.nsv", "plan   c {\n   pick(plate_1)\n    }\n"),
    ];
    for (name, text) in files {
        std::fs::write(src.join(name), text).unwrap();
    }
    let formatted = dir.join("formatted");
    copy_dir(&src, &formatted);
    ok(&nsvlac(&["fmt", s(&formatted)], None));
    let want = snapshot(&formatted);
    for (name, text) in files {
        assert_ne!(want[name], text.as_bytes(), "{name} is already formatted");
    }
    let work = dir.join("work");
    let mut points = 0;
    for n in 1.. {
        assert!(n < 20, "fmt never finished");
        copy_dir(&src, &work);
        if !crashed(&nsvlac(&["fmt", s(&work)], Some(n))) {
            break;
        }
        points += 1;
        for (name, text) in files {
            let now = std::fs::read(work.join(name)).unwrap();
            assert!(
                now == text.as_bytes() || now == want[name],
                "killed at write point {n}: {name} is neither the old text nor the formatted one"
            );
        }
        // Running again finishes the job.
        ok(&nsvlac(&["fmt", s(&work)], None));
        for (name, _) in files {
            assert_eq!(std::fs::read(work.join(name)).unwrap(), want[name]);
        }
    }
    assert_eq!(points, files.len());
    let _ = std::fs::remove_dir_all(&dir);
}
