//! The shipped 1-shot checkpoint (`models/nsvla-1shot/`, rebuilt by the commands in
//! `runtime/LEARNING.md`) works from a clone: `nsvlac run --policy models/nsvla-1shot`
//! executes it with the execution its config names, `--record` writes the episode's
//! steps, and the directory holds weights and config only (no optimiser state); the same
//! for the RL fine-tuned `models/nsvla-1shot-rl30/`.

mod common;

use common::json;
use std::path::PathBuf;

const SHIPPED: &str = "models/nsvla-1shot";
const RL: &str = "models/nsvla-1shot-rl30";
const TASK: &str =
    "tests/libero/libero_object/pick_up_the_tomato_sauce_and_place_it_in_the_basket.bddl";

/// The checkpoint directory `rel` (from the repository root) holds exactly its config and
/// weights; returns its path.
fn holds_weights_and_config_only(rel: &str) -> PathBuf {
    let dir = common::repo().join(rel);
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["config.json", "model.safetensors"], "{rel}");
    dir
}

#[test]
fn the_shipped_checkpoint_holds_weights_and_config_only() {
    let dir = holds_weights_and_config_only(SHIPPED);
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).unwrap()).unwrap();
    assert_eq!(config["format"], "nsvla.policy/1");
    assert!(
        config["execution"].is_object(),
        "the checkpoint names the execution its figures were measured with"
    );
}

/// `nsvlac run` of checkpoint `policy` on [`TASK`] (seed 3, 20 steps), recording to `record`.
fn run_recorded(policy: &str, record: &std::path::Path) -> std::process::Output {
    common::nsvlac(
        &[
            "run",
            "--scene",
            TASK,
            "--policy",
            policy,
            "--seed",
            "3",
            "--horizon",
            "20",
            "--record",
            record.to_str().unwrap(),
            "--format",
            "json",
        ],
        "",
    )
}

#[test]
fn the_shipped_checkpoint_runs_an_episode_and_records_its_steps() {
    let scratch = common::scratch("shipped-run");
    let record: PathBuf = scratch.join("episode.json");
    let o = run_recorded(SHIPPED, &record);
    let doc = json(&o);
    assert!(o.status.success(), "{}", common::text(&o.stderr));
    assert_eq!(doc["controller"], "nsvla");
    let steps = doc["steps"].as_u64().unwrap();
    assert!(steps > 0 && steps <= 20, "{steps}");
    let ep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&record).unwrap()).unwrap();
    let recorded = ep["steps"].as_array().unwrap();
    assert_eq!(recorded.len() as u64, steps);
    assert_eq!(ep["seed"], 3);
    for (t, s) in recorded.iter().enumerate() {
        assert_eq!(s["obs"]["step"], t as u64);
        let a = s["executed"].as_array().unwrap();
        assert_eq!(a.len(), 7);
        assert!(a.iter().all(|v| v.as_f64().unwrap().abs() <= 1.0), "{a:?}");
    }
    // The same seed gives the same episode, bit for bit.
    let again = scratch.join("again.json");
    let o2 = run_recorded(SHIPPED, &again);
    assert!(o2.status.success());
    assert_eq!(
        std::fs::read(&record).unwrap(),
        std::fs::read(&again).unwrap()
    );
}

#[test]
fn the_shipped_fine_tuned_checkpoint_runs_from_the_repository() {
    holds_weights_and_config_only(RL);
    let scratch = common::scratch("shipped-rl-run");
    let o = run_recorded(RL, &scratch.join("episode.json"));
    assert!(o.status.success(), "{}", common::text(&o.stderr));
    assert_eq!(json(&o)["controller"], "nsvla");
}
