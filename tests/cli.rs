//! `nsvlac compile` and `nsvlac check` through the real binary: exit codes (0 ok, 1 input
//! errors, 2 usage or unreadable files), the JSON contract (`{"plan": null, "diagnostics"}`
//! on failure, the plan IR document on success), standard input as `-`; `compile --batch`
//! (one JSON line out per line in, in input order, each what `compile --format json`
//! prints for it, the same for every number of worker threads).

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
        // The grammar route only: the semantic route is tested in tests/semantic_route.rs.
        .env("NSVLA_SEMANTIC", "off")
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

// ---- compile --batch ----------------------------------------------------------------

fn batch_json(s: &[u8]) -> serde_json::Value {
    serde_json::from_slice(s)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(s)))
}

const LINES: [(&str, Option<&str>); 7] = [
    ("put the mug on the plate", None),
    (
        "put the white mug on the left plate and close the microwave",
        None,
    ),
    (
        "put the bowl on the plate",
        Some("tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl"),
    ),
    (
        "put the mug on the plate",
        Some("tests/calvin/calvin_holding_red.nsv"),
    ),
    (
        "put the mug on the plate",
        Some("tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl"),
    ),
    ("frobnicate the mug", None),
    (
        "open the middle drawer of the cabinet",
        Some("tests/libero/libero_goal/open_the_middle_drawer_of_the_cabinet.bddl"),
    ),
];

#[test]
fn each_batch_line_is_what_one_compile_prints_for_it_in_input_order_for_any_thread_count() {
    let dir = std::env::temp_dir().join(format!("nsvlac-batch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("batch.jsonl");
    let mut text = String::new();
    for (instruction, scene) in LINES {
        let line = match scene {
            Some(s) => serde_json::json!({"instruction": instruction, "scene": s}),
            None => serde_json::json!({"instruction": instruction}),
        };
        text.push_str(&line.to_string());
        text.push('\n');
    }
    std::fs::write(&file, &text).unwrap();
    let path = file.to_str().unwrap();
    let one = nsvlac(&["compile", "--batch", path, "--jobs", "1"], None);
    let many = nsvlac(&["compile", "--batch", path, "--jobs", "3"], None);
    assert_eq!(
        one.stdout, many.stdout,
        "output depends on the thread count"
    );
    // One line fails (an unknown verb): exit 1.
    assert_eq!(one.status.code(), Some(1));
    let out: Vec<&[u8]> = one
        .stdout
        .split(|b| *b == b'\n')
        .filter(|l| !l.is_empty())
        .collect();
    assert_eq!(out.len(), LINES.len());
    for ((instruction, scene), got) in LINES.iter().zip(out) {
        let mut args = vec!["compile", "--format", "json"];
        if let Some(s) = scene {
            args.extend(["--scene", s]);
        }
        args.push(instruction);
        let single = nsvlac(&args, None);
        let line: serde_json::Value = serde_json::from_slice(got).expect("a JSON line");
        assert_eq!(line, json(&single), "{instruction} in {scene:?}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_bad_batch_line_gets_its_own_diagnostic_and_the_others_compile() {
    let dir = std::env::temp_dir().join(format!("nsvlac-batch-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.jsonl");
    std::fs::write(
        &file,
        "{\"instruction\": \"put the mug on the plate\"}\nnot json\n{\"scene\": \"kitchen\"}\n\n{\"instruction\": \"put the mug on the plate\", \"scene\": \"no/such/file.bddl\"}\n",
    )
    .unwrap();
    let o = nsvlac(&["compile", "--batch", file.to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(1));
    let lines: Vec<serde_json::Value> = o
        .stdout
        .split(|b| *b == b'\n')
        .filter(|l| !l.is_empty())
        .map(batch_json)
        .collect();
    assert_eq!(lines.len(), 4, "blank lines are skipped");
    assert_eq!(lines[0]["version"], "nsvla.plan/1");
    for l in &lines[1..] {
        assert!(l["plan"].is_null(), "{l}");
        assert!(!l["diagnostics"].as_array().unwrap().is_empty(), "{l}");
    }
    assert_eq!(lines[1]["diagnostics"][0]["code"], "E0001");
    assert_eq!(lines[1]["diagnostics"][0]["line"], 2);
    std::fs::remove_dir_all(&dir).ok();
}
