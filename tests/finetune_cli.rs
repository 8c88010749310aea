//! `nsvlac finetune` through the real binary on one LIBERO task with a tiny untrained
//! network (the machinery, not the policy's quality, is tested): the JSON report, the
//! checkpoint files and the plot, `eval` of the result, `--resume` with more iterations (to
//! the same bytes as an uninterrupted run), and the diagnostics of a bad configuration and a
//! missing policy.

mod common;

use common::{codes, json, nsvlac, text};
use nsvla_runtime::policy::checkpoint;
use nsvla_runtime::policy::features::{ArchConfig, OpVocab};
use nsvla_runtime::policy::Policy;
use std::process::Output;

const SUITE: &str = "tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl";

fn cli(args: &[&str]) -> Output {
    nsvlac(args, "")
}

#[test]
fn a_policy_is_fine_tuned_evaluated_and_resumed_through_the_cli() {
    let root = common::scratch("finetune-cli");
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
    let o = run(&[
        "--policy", bc_s, "--out", out_s, "--group", "2", "--iters", "1", "--plot", png_s,
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let doc = json(&o);
    assert_eq!(doc["format"], "nsvlac.finetune/1");
    assert_eq!(doc["ok"], true);
    let report = &doc["report"];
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

    let o = cli(&[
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
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(json(&o)["report"]["overall"]["success_rate"].is_number());

    let o = run(&["--out", out_s, "--group", "2", "--resume", "--iters", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let doc = json(&o);
    let report = &doc["report"];
    assert_eq!(report["iterations"], 2);
    assert_eq!(report["log"].as_array().unwrap().len(), 2);
    assert!(
        !out.join("rl-0001.safetensors").exists(),
        "the old state is removed"
    );
    // The resumed run ends where an uninterrupted two-iteration run does, byte for byte
    // (weights, optimiser, prototypes, baselines, sampler state) and line for line in the
    // log except its wall times.
    let whole = root.join("whole");
    let whole_s = whole.to_str().unwrap();
    let o = run(&[
        "--policy", bc_s, "--out", whole_s, "--group", "2", "--iters", "2",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for f in ["model.safetensors", "rl-0002.safetensors", "config.json"] {
        let (a, b) = (std::fs::read(out.join(f)), std::fs::read(whole.join(f)));
        assert!(a.unwrap() == b.unwrap(), "{f} of the resumed run differs");
    }
    let timeless = |dir: &std::path::Path| -> Vec<serde_json::Value> {
        let log = std::fs::read_to_string(dir.join("finetune_log.jsonl")).unwrap();
        log.lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                for k in ["collect_s", "update_s", "wall_s", "rollout_s"] {
                    v.as_object_mut().unwrap().remove(k);
                }
                v
            })
            .collect()
    };
    assert_eq!(timeless(&out), timeless(&whole));
    assert_eq!(timeless(&whole).len(), 2);

    // A group of one has no group-relative advantage: a configuration error (exit 1).
    let other = root.join("other");
    let other_s = other.to_str().unwrap();
    // In JSON the diagnostics are in the document, and `ok` is false.
    let o = run(&["--policy", bc_s, "--out", other_s, "--group", "1"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let doc = json(&o);
    assert_eq!(
        (&doc["ok"], &doc["report"]),
        (&false.into(), &serde_json::Value::Null)
    );
    assert_eq!(codes(&doc), ["E0955"]);
    // A missing policy is E0950, an unreadable configuration E0001 (exit 2), in text too.
    let missing = root.join("nothing");
    let o = cli(&[
        "finetune",
        "--suite",
        SUITE,
        "--policy",
        missing.to_str().unwrap(),
        "--out",
        other_s,
    ]);
    assert_ne!(o.status.code(), Some(0));
    assert!(text(&o.stderr).contains("E0950"), "{}", text(&o.stderr));
    let o = run(&[
        "--policy",
        bc_s,
        "--out",
        other_s,
        "--config",
        missing.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert_eq!(codes(&json(&o)), ["E0001"]);
    // `--config -` reads the configuration from standard input.
    let o = nsvlac(
        &[
            &base[..],
            &["--policy", bc_s, "--out", other_s, "--config", "-"],
        ]
        .concat(),
        r#"{"group": 1}"#,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert_eq!(codes(&json(&o)), ["E0955"]);
    let _ = std::fs::remove_dir_all(&root);
}
