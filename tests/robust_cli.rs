//! `nsvlac eval --perturb` (the robustness suite) and `eval` on the zero-shot scenes
//! (`tests/zeroshot/`), through the real CLI; few, short episodes.

mod common;

use common::{codes, json};

const TASK: &str =
    "tests/libero/libero_object/pick_up_the_tomato_sauce_and_place_it_in_the_basket.bddl";

fn eval(extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "eval",
        "--episodes",
        "1",
        "--seed",
        "7",
        "--horizon",
        "12",
        "--jobs",
        "2",
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--format", "json"]);
    common::nsvlac(&args, "")
}

#[test]
fn a_perturbed_eval_reports_each_cell_against_the_clean_run_and_repeats_itself() {
    let run = || {
        eval(&[
            "--suite",
            TASK,
            "--expert",
            "--perturb",
            "noise=2",
            "--perturb",
            "language=3",
            "--perturb",
            "distractors=1",
        ])
    };
    let o = run();
    assert!(o.status.success(), "{}", common::text(&o.stderr));
    let doc = json(&o);
    let r = &doc["robustness"];
    assert_eq!(r["format"], "nsvla.robustness/1");
    assert_eq!(r["clean"]["spec"], "clean");
    let specs: Vec<&str> = r["cells"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["spec"].as_str().unwrap())
        .collect();
    assert_eq!(specs, ["distractors=1", "noise=2", "language=3"]);
    for c in r["cells"].as_array().unwrap() {
        assert_eq!(c["overall"]["episodes"], 1);
        assert!(c["meaning"].as_str().unwrap().len() > 3);
    }
    assert_eq!(r["kinds"].as_array().unwrap().len(), 3);
    // The clean report is the plain eval's.
    assert_eq!(doc["report"]["format"], "nsvla.eval/2");
    assert!(doc["report"].get("perturbation").is_none());
    // Same seed, same numbers.
    let again = json(&run());
    for (a, b) in r["cells"]
        .as_array()
        .unwrap()
        .iter()
        .zip(again["robustness"]["cells"].as_array().unwrap())
    {
        assert_eq!(a["tasks"], b["tasks"]);
    }
}

#[test]
fn an_unknown_perturbation_or_level_is_refused_with_e0961() {
    for bad in ["wind", "robot=4"] {
        let o = eval(&["--suite", TASK, "--expert", "--perturb", bad]);
        assert_eq!(o.status.code(), Some(1), "{bad}");
        let doc = json(&o);
        assert_eq!(codes(&doc), ["E0961"], "{bad}");
    }
    // A suite the rewrites file does not cover cannot be measured on rewrites.
    let o = eval(&[
        "--suite",
        "tests/zeroshot",
        "--expert",
        "--perturb",
        "language=1",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(codes(&json(&o)), ["E0961"]);
}

#[test]
fn the_shipped_policy_runs_on_every_zero_shot_scene_and_each_compiles() {
    let o = eval(&[
        "--suite",
        "tests/zeroshot",
        "--policy",
        "models/nsvla-1shot",
    ]);
    assert!(o.status.success(), "{}", common::text(&o.stderr));
    let doc = json(&o);
    let tasks = doc["report"]["tasks"].as_array().unwrap();
    assert!((5..=8).contains(&tasks.len()), "{}", tasks.len());
    for t in tasks {
        assert!(t["compile_error"].is_null(), "{t}");
        assert!(t["suite"].as_str().unwrap().starts_with("zeroshot_"));
    }
    let all = &doc["report"]["overall"];
    assert!(all["success_rate"].is_number() && all["pscr"].is_number());
}
