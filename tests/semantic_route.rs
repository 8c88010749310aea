//! The semantic second route through the real binary, in both modes:
//! - with the model (`models/all-minilm-l6-v2` or `$NSVLA_MODEL_DIR`; without it these
//!   tests print `skipped` and pass, unless `NSVLA_REQUIRE_MODEL=1`, as CI sets): a noun
//!   phrase nothing fits by its words is grounded with `W0202` (what was assumed, the
//!   scores), an unknown verb read as a verb class with `W0203`, and a phrase the route is
//!   not sure of keeps its `E0202` with the best candidates as fixes;
//! - without the model (`NSVLA_MODEL_DIR` pointing at an empty directory): the grammar
//!   route's result, plus one `N0203` saying the route is off.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn model_dir() -> PathBuf {
    match std::env::var_os("NSVLA_MODEL_DIR") {
        Some(d) if !d.is_empty() => PathBuf::from(d),
        _ => repo().join("models/all-minilm-l6-v2"),
    }
}

/// Whether the model is there; panics when CI requires it.
fn have_model() -> bool {
    let ok = ["model.safetensors", "tokenizer.json", "config.json"]
        .iter()
        .all(|f| model_dir().join(f).is_file());
    if !ok {
        if std::env::var("NSVLA_REQUIRE_MODEL").as_deref() == Ok("1") {
            panic!(
                "NSVLA_REQUIRE_MODEL=1 but there is no model at {}",
                model_dir().display()
            );
        }
        eprintln!(
            "skipped: no model at {} (scripts/fetch-model.sh)",
            model_dir().display()
        );
    }
    ok
}

fn compile(instruction: &str, scene: &str, model: Option<&Path>) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .args(["compile", instruction, "--scene", scene, "--format", "json"])
        .current_dir(repo())
        .env("NO_COLOR", "1")
        .env_remove("NSVLA_SEMANTIC")
        .env("NSVLA_MODEL_DIR", model.unwrap_or(&model_dir()))
        .output()
        .expect("runs")
}

fn json(bytes: &[u8]) -> serde_json::Value {
    serde_json::from_slice(bytes)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(bytes)))
}

/// Steps of a plan document as `op arg...`.
fn steps(plan: &serde_json::Value) -> Vec<String> {
    plan["steps"]
        .as_array()
        .expect("steps")
        .iter()
        .map(|s| {
            let mut out = s["op"].as_str().unwrap().to_string();
            for (_, v) in s["args"].as_object().unwrap() {
                out.push(' ');
                out.push_str(v.as_str().unwrap());
            }
            out
        })
        .collect()
}

fn codes(diags: &serde_json::Value) -> Vec<String> {
    diags
        .as_array()
        .map(|a| {
            a.iter()
                .map(|d| d["code"].as_str().unwrap().to_string())
                .collect()
        })
        .unwrap_or_default()
}

const BOWL_PLATE: &str = "tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl";
const KITCHEN3: &str =
    "tests/libero/libero_10/KITCHEN_SCENE3_turn_on_the_stove_and_put_the_moka_pot_on_it.bddl";

#[test]
fn a_noun_phrase_nothing_fits_by_its_words_is_grounded_by_the_route_with_a_warning_and_its_score() {
    if !have_model() {
        return;
    }
    let out = compile("pick up the fryingpan", KITCHEN3, None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let plan = json(&out.stdout);
    assert_eq!(steps(&plan)[0], "pick chefmate_8_frypan_1");
    let warnings = json(&out.stderr);
    let w = warnings
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "W0202")
        .unwrap_or_else(|| panic!("no W0202 in {warnings}"));
    let text = w.to_string();
    assert!(
        text.contains("chefmate_8_frypan_1") && text.contains("score"),
        "{text}"
    );
}

#[test]
fn an_unknown_verb_the_route_is_unsure_of_stays_an_error_with_its_best_verb_classes_in_a_note() {
    if !have_model() {
        return;
    }
    // "plonk" is in no lexicon or WordNet entry, and its nearest verb classes are close
    // together and far below the accept score: refused, with what the route considered.
    let out = compile("plonk the moka pot on the stove", KITCHEN3, None);
    assert_eq!(out.status.code(), Some(1));
    let v = json(&out.stdout);
    assert!(v["plan"].is_null(), "{v}");
    let e = v["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "E0101")
        .unwrap_or_else(|| panic!("no E0101 in {v}"));
    let text = e.to_string();
    assert!(
        text.contains("semantic route") && text.contains("not assumed"),
        "{text}"
    );
}

#[test]
fn a_thing_the_scene_does_not_have_stays_an_error_with_the_routes_best_candidates_as_fixes() {
    if !have_model() {
        return;
    }
    let out = compile("pick up the spoon", BOWL_PLATE, None);
    assert_eq!(out.status.code(), Some(1));
    let v = json(&out.stdout);
    let e = v["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "E0202")
        .unwrap_or_else(|| panic!("no E0202 in {v}"));
    assert!(e.to_string().contains("semantic route"), "{e}");
    assert!(!e["fixes"].as_array().unwrap().is_empty(), "{e}");
}

#[test]
fn without_the_model_compile_behaves_as_the_grammar_route_and_says_once_that_the_route_is_off() {
    let empty = std::env::temp_dir().join(format!("nsvla-no-model-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let out = compile(
        "pick up the skillet and the spatula",
        KITCHEN3,
        Some(&empty),
    );
    assert_eq!(out.status.code(), Some(1));
    let c = codes(&json(&out.stdout)["diagnostics"]);
    assert!(c.contains(&"E0202".to_string()), "{c:?}");
    assert_eq!(c.iter().filter(|c| *c == "N0203").count(), 1, "{c:?}");
    // A compile the grammar resolves says nothing about the route.
    let out = compile("put the moka pot on the stove", KITCHEN3, Some(&empty));
    assert!(out.status.success());
    assert!(!String::from_utf8_lossy(&out.stderr).contains("N0203"));
    std::fs::remove_dir_all(&empty).unwrap();
}
