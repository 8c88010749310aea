//! `nsvlac check FILE.nsv ...` through the real binary: declaration checks and every plan
//! checked against its scene by the driver's checker (`src/cmd/check_nsv.rs`).

use std::path::PathBuf;
use std::process::{Command, Output};

fn check(args: &[&str], dir: &std::path::Path) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .arg("check")
        .args(args)
        .current_dir(dir)
        // The grammar route only: the semantic route is tested in tests/semantic_route.rs.
        .env("NSVLA_SEMANTIC", "off")
        .env("NO_COLOR", "1")
        .output()
        .expect("nsvlac runs");
    out
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nsvlac-check-nsv-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_examples_check_clean() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = check(&["examples/"], &root);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_plan_that_breaks_a_precondition_is_an_error_at_its_step() {
    let dir = tmp("val");
    std::fs::write(
        dir.join("drawer.nsv"),
        "plan p {\n  pick akita_black_bowl_1\n  place_in akita_black_bowl_1 wooden_cabinet_1_top_region\n}\n",
    )
    .unwrap();
    let out = check(&["drawer.nsv"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("[E0401]"), "{err}");
    assert!(err.contains("drawer.nsv:3:3"), "{err}");
    assert!(err.contains("open it first"), "{err}");

    let out = check(&["--format", "json", "drawer.nsv"], &dir);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["files"][0]["ok"], false);
    assert_eq!(v["files"][0]["plans"][0]["valid"], false);
    assert_eq!(v["files"][0]["diagnostics"][0]["code"], "E0401");

    let out = check(&["missing.nsv"], &dir);
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn stdlib_files_check_against_the_files_they_build_on() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    // Not against a session that already holds them: no E0802 duplicates.
    for f in [
        "types.nsv",
        "primitives.nsv",
        "lexicon.nsv",
        "categories.nsv",
        "scenes.nsv",
    ] {
        let out = check(&[&format!("stdlib/{f}")], &root);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{f}: {err}");
        assert!(!err.contains("E0802"), "{f}: {err}");
    }
    // An edited copy is still checked: a primitive over a type that does not exist.
    let dir = tmp("stdlib").join("stdlib");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root.join("stdlib/primitives.nsv")).unwrap();
    let broken = text.replacen("pick(object: Graspable)", "pick(object: Grasable)", 1);
    assert_ne!(text, broken);
    std::fs::write(dir.join("primitives.nsv"), broken).unwrap();
    let out = check(&["stdlib/primitives.nsv"], dir.parent().unwrap());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("Grasable") && !err.contains("E0802"), "{err}");
}
