//! The learning pipeline through the real CLI, in a tiny configuration (seconds):
//! `nsvlac demos` -> `nsvlac train` -> `nsvlac eval` / `nsvlac run --policy`, plus the
//! diagnostics for a missing demonstration directory and a corrupt checkpoint.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::json;

fn nsvlac(args: &[&str]) -> Output {
    common::nsvlac(args, "")
}

fn tmp(name: &str) -> PathBuf {
    common::scratch(&format!("learn-cli-{name}"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const TASK: &str = "tests/libero/libero_spatial/pick_up_the_black_bowl_from_table_center_and_place_it_on_the_plate.bddl";

/// A tiny architecture and schedule: the pipeline, not the policy's quality, is tested.
const TINY: &str = r#"{
  "arch": {"horizon": 4, "top_k": 3, "flat_k": 3, "d_embed": 32, "solver_hidden": 32,
           "solver_blocks": 1, "cls_hidden": 16},
  "epochs": 6, "eval_every": 3, "batch_size": 64, "lr": 0.003
}"#;

#[test]
fn demos_train_eval_and_run_end_to_end() {
    let dir = tmp("e2e");
    let demos = dir.join("demos");
    let ckpt = dir.join("policy");
    let cfg = dir.join("tiny.json");
    std::fs::write(&cfg, TINY).unwrap();

    // Two expert demonstrations of one task: one trains, the other is held out.
    let o = nsvlac(&[
        "demos",
        "--scenes",
        "tests/libero/libero_spatial",
        "--filter",
        "from_table_center",
        "--per-task",
        "2",
        "--seed",
        "0",
        "--out",
        s(&demos),
        "--format",
        "json",
    ]);
    assert!(
        o.status.success(),
        "demos failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(json(&o)["kept"], 2);

    let o = nsvlac(&[
        "train",
        "--demos",
        s(&demos),
        "--out",
        s(&ckpt),
        "--config",
        s(&cfg),
        "--seed",
        "3",
        "--format",
        "json",
    ]);
    assert!(
        o.status.success(),
        "train failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r = json(&o)["report"].clone();
    assert_eq!(r["train_episodes"], 1);
    assert_eq!(r["heldout_episodes"], 1);
    assert_eq!(r["epochs"], 6);
    for f in [
        "config.json",
        "model.safetensors",
        "train_log.jsonl",
        "state.json",
    ] {
        assert!(ckpt.join(f).is_file(), "{f} missing from the checkpoint");
    }
    let log = std::fs::read_to_string(ckpt.join("train_log.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = log
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2, "{log}");
    let l2 = |i: usize| lines[i]["train_solver_l2"].as_f64().unwrap();
    assert!(l2(1) < l2(0), "the training loss does not fall: {log}");
    assert!(lines[1]["heldout_solver_l2"]
        .as_f64()
        .is_some_and(f64::is_finite));

    let plot = dir.join("eval.png");
    let o = nsvlac(&[
        "eval",
        "--suite",
        TASK,
        "--policy",
        s(&ckpt),
        "--episodes",
        "2",
        "--seed",
        "5",
        "--horizon",
        "60",
        "--plot",
        s(&plot),
        "--format",
        "json",
    ]);
    assert!(
        o.status.success(),
        "eval failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let e = json(&o)["report"].clone();
    assert_eq!(e["agent"], "nsvla");
    assert_eq!(e["tasks"].as_array().unwrap().len(), 1);
    let eps = e["tasks"][0]["episodes"].as_array().unwrap();
    assert_eq!(eps.len(), 2);
    assert_ne!(eps[0]["seed"], eps[1]["seed"]);
    for ep in eps {
        assert!(ep["steps"].as_u64().unwrap() <= 60);
        assert!(ep["error"].is_null(), "{ep}");
    }
    let sr = e["overall"]["success_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&sr));
    assert_eq!(e["suites"][0]["suite"], "libero_spatial");
    let png = std::fs::read(&plot).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    // Same seed, same result (episodes run on two threads).
    let o2 = nsvlac(&[
        "eval",
        "--suite",
        TASK,
        "--policy",
        s(&ckpt),
        "--episodes",
        "2",
        "--seed",
        "5",
        "--horizon",
        "60",
        "--threads",
        "1",
        "--format",
        "json",
    ]);
    let e2 = json(&o2)["report"].clone();
    assert_eq!(e["tasks"][0]["episodes"], e2["tasks"][0]["episodes"]);

    // The diagnostics: every episode keeps its pointer trace and a cause; with the
    // oracle pointer a failure is never the pointer's premature advance.
    let o = nsvlac(&[
        "eval",
        "--suite",
        TASK,
        "--policy",
        s(&ckpt),
        "--episodes",
        "2",
        "--seed",
        "5",
        "--horizon",
        "60",
        "--oracle-pointer",
        "--replan",
        "2",
        "--ensemble",
        "0.5",
        "--grip-close-above",
        "0.5",
        "--format",
        "json",
    ]);
    assert!(
        o.status.success(),
        "eval --oracle-pointer failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let doc = json(&o);
    assert_eq!(doc["format"], "nsvlac.eval/1");
    let e = doc["report"].clone();
    assert_eq!(e["format"], "nsvla.eval/2");
    assert_eq!(e["oracle_pointer"], true);
    assert_eq!(e["execution"]["replan_every"], 2);
    assert_eq!(e["execution"]["grip_close_above"], 0.5);
    for ep in e["tasks"][0]["episodes"].as_array().unwrap() {
        assert_eq!(ep["trace"].as_array().unwrap().len(), 2, "{ep}");
        let cause = ep["diagnosis"]["cause"].as_str().unwrap();
        assert_ne!(cause, "pointer_premature", "{ep}");
        assert_eq!(ep["success"] == true, cause == "success", "{ep}");
    }
    let o = nsvlac(&[
        "eval",
        "--suite",
        TASK,
        "--policy",
        s(&ckpt),
        "--ensemble",
        "lots",
    ]);
    assert!(!o.status.success());
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));

    let o = nsvlac(&[
        "run",
        "--scene",
        TASK,
        "--policy",
        s(&ckpt),
        "--seed",
        "5",
        "--horizon",
        "40",
        "--format",
        "json",
    ]);
    let r = json(&o);
    assert_eq!(r["controller"], "nsvla");
    assert!(r["steps"].as_u64().unwrap() <= 40);

    // A corrupt checkpoint is a diagnostic and a non-zero exit, not a panic.
    let w = ckpt.join("model.safetensors");
    let mut bytes = std::fs::read(&w).unwrap();
    let n = bytes.len();
    bytes[n - 3] ^= 0x55;
    std::fs::write(&w, bytes).unwrap();
    let o = nsvlac(&[
        "eval",
        "--suite",
        TASK,
        "--policy",
        s(&ckpt),
        "--episodes",
        "1",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("[E0952]"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn train_without_demonstrations_is_a_diagnostic() {
    let dir = tmp("empty");
    let o = nsvlac(&["train", "--demos", s(&dir), "--out", s(&dir.join("p"))]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no successful demonstration"), "{err}");
    // A bad hyper-parameter is a diagnostic before any work is done.
    let demos = dir.join("demos");
    let o = nsvlac(&[
        "demos",
        "--scenes",
        "tests/libero/libero_spatial",
        "--filter",
        "from_table_center",
        "--per-task",
        "1",
        "--out",
        s(&demos),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = nsvlac(&[
        "train",
        "--demos",
        s(&demos),
        "--out",
        s(&dir.join("p")),
        "--input-noise=-1",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("input_noise"), "{err}");
    assert!(!dir.join("p").join("model.safetensors").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
