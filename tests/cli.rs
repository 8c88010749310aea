//! `nsvlac compile` and `nsvlac check` through the real binary: exit codes (0 ok, 1 input
//! errors, 2 usage or unreadable files), the JSON contract (`{"plan": null, "diagnostics"}`
//! on failure, the plan IR document on success), standard input as `-`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn nsvlac(args: &[&str], stdin: Option<&str>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .args(args)
        .current_dir(repo())
        .env("NO_COLOR", "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let mut input = child.stdin.take().unwrap();
    input.write_all(stdin.unwrap_or("").as_bytes()).unwrap();
    drop(input);
    child.wait_with_output().expect("finishes")
}

fn text(o: &[u8]) -> String {
    String::from_utf8_lossy(o).into_owned()
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", text(&o.stdout)))
}

fn codes(v: &serde_json::Value) -> Vec<String> {
    v["diagnostics"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|d| d["code"].as_str().unwrap_or("").to_string())
                .collect()
        })
        .unwrap_or_default()
}

fn scratch(name: &str, file: &str, content: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nsvlac-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(file);
    std::fs::write(&p, content).unwrap();
    p
}

#[test]
fn compile_the_readme_instruction() {
    let o = nsvlac(&["compile", "put the mug on the plate"], None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("pick") && out.contains("place_on"), "{out}");
    assert!(
        text(&o.stderr).contains("N0402"),
        "the inserted pick is reported"
    );
}

#[test]
fn compile_json_is_a_plan_document() {
    let o = nsvlac(
        &["compile", "--format", "json", "put the mug on the plate"],
        None,
    );
    assert_eq!(o.status.code(), Some(0));
    let v = json(&o);
    assert_eq!(v["version"], "nsvla.plan/1");
    let ops: Vec<&str> = v["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["op"].as_str().unwrap())
        .collect();
    assert_eq!(ops, ["pick", "place_on"]);
    // Notes still reach the caller, as JSON on stderr.
    let notes: serde_json::Value = serde_json::from_slice(&o.stderr).expect("stderr JSON");
    assert_eq!(notes[0]["code"], "N0402");
}

#[test]
fn compile_failure_in_json_has_a_null_plan() {
    let o = nsvlac(
        &["compile", "--format", "json", "plase the mug on the plate"],
        None,
    );
    assert_eq!(o.status.code(), Some(1));
    let v = json(&o);
    assert!(v["plan"].is_null());
    assert_eq!(codes(&v), ["E0101"]);
    let d = &v["diagnostics"][0];
    assert_eq!(d["severity"], "error");
    assert!(
        d.to_string().contains("place"),
        "did-you-mean is carried: {d}"
    );
}

#[test]
fn compile_reads_standard_input() {
    let o = nsvlac(&["compile", "-"], Some("open the microwave\n"));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("open"));
}

#[test]
fn compile_a_bddl_task_from_its_own_language() {
    let o = nsvlac(
        &[
            "compile",
            "--format",
            "json",
            "--scene",
            "tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v = json(&o);
    assert!(v["goal"].to_string().contains("plate_1"), "{}", v["goal"]);
}

#[test]
fn a_missing_scene_file_is_a_usage_error() {
    let o = nsvlac(
        &["compile", "--scene", "no/such/file.bddl", "open the drawer"],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("E0001"), "{}", text(&o.stderr));
}

#[test]
fn check_a_strict_plan_that_is_valid() {
    let p = scratch(
        "valid",
        "plan.json",
        r#"[{"op":"pick","args":{"object":"white_mug"}},{"op":"place_on","args":{"object":"mug","support":"plate"}}]"#,
    );
    let o = nsvlac(&["check", "--plan", p.to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("porcelain_mug_1"));
}

#[test]
fn check_a_plan_with_an_unmet_precondition() {
    let plan = r#"[{"op":"pick","args":{"object":"mug"}},{"op":"place_in","args":{"object":"mug","container":"microwave"}}]"#;
    let o = nsvlac(&["check", "--format", "json", "--plan", "-"], Some(plan));
    assert_eq!(o.status.code(), Some(1));
    let v = json(&o);
    assert!(v["plan"].is_null());
    assert!(codes(&v).contains(&"E0401".to_string()), "{v}");
}

#[test]
fn check_a_plan_against_a_bddl_scene() {
    let p = scratch(
        "bddl",
        "plan.json",
        r#"[{"op":"pick","args":{"object":"black_bowl"}}]"#,
    );
    let o = nsvlac(
        &[
            "check",
            "--plan",
            p.to_str().unwrap(),
            "--scene",
            "tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("E0404"), "{}", text(&o.stderr));
}

#[test]
fn check_malformed_json_points_at_it() {
    let o = nsvlac(
        &["check", "--format", "json", "--plan", "-"],
        Some("[{\"op\": \"pick\",\n"),
    );
    assert_eq!(o.status.code(), Some(1));
    let v = json(&o);
    assert_eq!(codes(&v), ["E0501"]);
}

#[test]
fn compile_without_an_instruction_is_a_usage_error_in_either_format() {
    let scene = "examples/09_new_vocabulary.nsv"; // its scene has no (:language ...)
    let o = nsvlac(&["compile", "--scene", scene], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("[E0003]"), "{}", text(&o.stderr));
    let o = nsvlac(&["compile", "--scene", scene, "--format", "json"], None);
    assert_eq!(o.status.code(), Some(2));
    let v = json(&o);
    assert!(v["plan"].is_null());
    assert_eq!(codes(&v), ["E0003"]);
}

#[test]
fn check_usage_errors() {
    let o = nsvlac(&["check"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("E0003"));
    let o = nsvlac(&["check", "--plan", "a.json", "b.nsv"], None);
    assert_eq!(o.status.code(), Some(2));
    let o = nsvlac(&["check", "--plan", "no/such/plan.json"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("E0001"));
}

#[test]
fn check_a_plan_in_json_mode_on_success_prints_the_document() {
    let p = scratch(
        "doc",
        "plan.json",
        r#"[{"op":"open","args":{"object":"microwave"}}]"#,
    );
    let o = nsvlac(
        &["check", "--format", "json", "--plan", p.to_str().unwrap()],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(json(&o)["steps"][0]["args"]["object"], "microwave_1");
}

#[test]
fn run_the_readme_instruction_with_the_scripted_expert() {
    let o = nsvlac(
        &[
            "run",
            "--solver",
            "scripted",
            "--seed",
            "1",
            "put the mug on the plate",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("success: true"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn run_with_trace_expert_prints_the_expert_s_phases_and_plans() {
    let o = nsvlac(
        &[
            "run",
            "--seed",
            "1",
            "--trace-expert",
            "put the mug on the plate",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains(": phase pick:approach (plan step 1)"), "{out}");
    assert!(out.contains(": place plan point "), "{out}");
    assert!(out.contains("success: true"), "{out}");
    let o = nsvlac(
        &[
            "run",
            "--seed",
            "1",
            "--trace-expert",
            "--format",
            "json",
            "put the mug on the plate",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v = json(&o);
    let trace = v["expert_trace"].as_array().expect("expert_trace array");
    assert!(trace
        .iter()
        .any(|e| e["event"] == "phase" && e["phase"] == "place:lower"));
    assert!(trace.iter().all(|e| e["step"].is_u64()));
    let o = nsvlac(
        &["run", "--format", "json", "put the mug on the plate"],
        None,
    );
    assert!(json(&o).get("expert_trace").is_none());
    // The learned policy has no expert trace to print.
    let o = nsvlac(
        &[
            "run",
            "--policy",
            "no-such-dir",
            "--trace-expert",
            "put the mug on the plate",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("--trace-expert"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn run_with_a_learned_solver_needs_a_policy() {
    let o = nsvlac(
        &["run", "--solver", "learned", "put the mug on the plate"],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("E0003"), "{}", text(&o.stderr));
}
