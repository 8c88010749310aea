//! `nsvlac finetune` through the real binary on one LIBERO task with a tiny untrained
//! network (the machinery, not the policy's quality, is tested): the JSON report, the
//! checkpoint files and the plot, `eval` of the result, `--resume` with more iterations,
//! and the diagnostics of a bad configuration and a missing policy.

use nsvla_runtime::policy::checkpoint;
use nsvla_runtime::policy::features::{ArchConfig, OpVocab};
use nsvla_runtime::policy::Policy;
use std::path::PathBuf;
use std::process::Command;

const SUITE: &str = "tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl";

fn finetune_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("nsvla_finetune_cli_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs the binary; returns (exit code, stdout, stderr).
fn cli(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("nsvlac runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_policy_is_fine_tuned_evaluated_and_resumed_through_the_cli() {
    let root = finetune_dir();
    let bc = root.join("bc");
    let arch = ArchConfig {
        horizon: 4,
        d_embed: 32,
        solver_hidden: 32,
        solver_blocks: 1,
        cls_hidden: 16,
        ..ArchConfig::default()
    };
    let policy = Policy::untrained(arch, OpVocab::new(["pick", "place_on"]), 1);
    checkpoint::save(&policy, &bc, "model.safetensors").unwrap();
    let out = root.join("rl");
    let png = root.join("rl.png");
    let (bc_s, out_s, png_s) = (
        bc.to_str().unwrap(),
        out.to_str().unwrap(),
        png.to_str().unwrap(),
    );
    let base = [
        "finetune",
        "--suite",
        SUITE,
        "--horizon",
        "16",
        "--seed",
        "4",
        "--format",
        "json",
    ];
    let run = |extra: &[&str]| {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        cli(&args)
    };
    let (code, stdout, stderr) = run(&[
        "--policy", bc_s, "--out", out_s, "--group", "2", "--iters", "1", "--plot", png_s,
    ]);
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).expect("JSON on stdout");
    assert_eq!(report["format"], "nsvla.finetune/1");
    assert_eq!(report["iterations"], 1);
    assert_eq!(report["log"][0]["rollouts"], 2);
    for f in [
        "finetune.json",
        "finetune_log.jsonl",
        "config.json",
        "model.safetensors",
        "rl-0001.safetensors",
        "anchor/config.json",
    ] {
        assert!(out.join(f).is_file(), "{f} is missing");
    }
    assert!(std::fs::metadata(&png).unwrap().len() > 0);

    let (code, stdout, stderr) = cli(&[
        "eval",
        "--suite",
        SUITE,
        "--policy",
        out_s,
        "--episodes",
        "1",
        "--horizon",
        "16",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("\"success_rate\""));

    let (code, stdout, stderr) = run(&["--out", out_s, "--group", "2", "--resume", "--iters", "2"]);
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["iterations"], 2);
    assert_eq!(report["log"].as_array().unwrap().len(), 2);
    assert!(
        !out.join("rl-0001.safetensors").exists(),
        "the old state is removed"
    );

    // A group of one has no group-relative advantage: a configuration error (exit 1).
    let other = root.join("other");
    let other_s = other.to_str().unwrap();
    let (code, _, stderr) = run(&["--policy", bc_s, "--out", other_s, "--group", "1"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("E0955"), "{stderr}");
    // A missing policy is E0950.
    let missing = root.join("nothing");
    let (code, _, stderr) = run(&["--policy", missing.to_str().unwrap(), "--out", other_s]);
    assert_ne!(code, 0);
    assert!(stderr.contains("E0950"), "{stderr}");
    let _ = std::fs::remove_dir_all(&root);
}
