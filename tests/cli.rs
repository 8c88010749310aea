//! `nsvlac compile` and `nsvlac check` through the real binary: exit codes (0 ok, 1 input
//! errors, 2 usage or unreadable files), the JSON contract (one `nsvlac.compilation/1`
//! document: the plan IR document or `null`, every diagnostic; validated against its
//! schema), standard input as `-`, completions and the man page; `compile --batch` (one
//! JSON line out per line in, in input order, each what `compile --format json` prints
//! for it, compacted, the same for every number of worker threads).

mod common;

use common::{codes, json, repo, text};

use std::path::PathBuf;
use std::process::{Command, Output};

fn nsvlac(args: &[&str], stdin: Option<&str>) -> Output {
    common::nsvlac(args, stdin.unwrap_or(""))
}

fn scratch(name: &str, file: &str, content: &str) -> PathBuf {
    let p = common::scratch(&format!("cli-{name}")).join(file);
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
fn compile_json_is_one_document_with_the_plan_and_its_notes() {
    let o = nsvlac(
        &["compile", "--format", "json", "put the mug on the plate"],
        None,
    );
    assert_eq!(o.status.code(), Some(0));
    let v = json(&o);
    assert_eq!(
        (&v["format"], &v["ok"]),
        (&"nsvlac.compilation/1".into(), &true.into())
    );
    assert_eq!(v["plan"]["version"], "nsvla.plan/1");
    let ops: Vec<&str> = v["plan"]["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["op"].as_str().unwrap())
        .collect();
    assert_eq!(ops, ["pick", "place_on"]);
    // Notes reach the caller in the same document; stderr stays empty.
    assert_eq!(codes(&v), ["N0402"]);
    assert_eq!(text(&o.stderr), "");
    // The plan inside validates against the published plan IR schema.
    let errors = nsvla_compiler::ir::schema::validate(
        &v["plan"],
        nsvla_compiler::ir::schema::Form::Document,
    );
    assert!(errors.is_empty(), "{errors:?}");
}

#[test]
fn what_compile_prints_in_json_can_be_run_and_checked() {
    let o = nsvlac(&["compile", "--format", "json", "open the microwave"], None);
    assert_eq!(o.status.code(), Some(0));
    let doc = text(&o.stdout);
    let o = nsvlac(&["check", "--format", "json", "--plan", "-"], Some(&doc));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stdout));
    assert_eq!(json(&o)["plan"]["steps"][0]["op"], "open");
    // Errors in it still point at the right line of the file (`microwave_9` would be
    // grounded as the scene's one microwave: a name nothing in the scene is).
    let broken = doc.replace("\"microwave_1\"", "\"toaster_9\"");
    let o = nsvlac(&["check", "--format", "json", "--plan", "-"], Some(&broken));
    assert_eq!(o.status.code(), Some(1));
    let v = json(&o);
    let line = broken
        .lines()
        .position(|l| l.contains("toaster_9"))
        .unwrap()
        + 1;
    assert_eq!(v["diagnostics"][0]["line"], line, "{v}");
}

#[test]
fn a_scene_can_come_from_standard_input() {
    let bddl = std::fs::read_to_string(
        repo().join("tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl"),
    )
    .unwrap();
    let o = nsvlac(
        &["compile", "--format", "json", "--scene", "-"],
        Some(&bddl),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stdout));
    assert!(json(&o)["plan"]["goal"].to_string().contains("plate_1"));
    let nsv = "scene s {\n  fixture main_table: kitchen_table\n  object plate_1: plate\n  region r on main_table ranges (0.0, 0.0, 0.1, 0.1)\n  init On(plate_1, main_table_r)\n}\n";
    let o = nsvlac(&["compile", "--scene", "-", "pick up the plate"], Some(nsv));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("plate_1"));
}

#[test]
fn completions_and_the_man_page_are_generated_from_the_command_line() {
    let o = nsvlac(&["completions", "bash"], None);
    assert_eq!(o.status.code(), Some(0));
    let script = text(&o.stdout);
    assert!(
        script.contains("complete -F") && script.contains("nsvlac"),
        "{script}"
    );
    for sub in [
        "compile", "check", "fmt", "lsp", "schema", "--jobs", "--filter",
    ] {
        assert!(
            script.contains(sub),
            "{sub} missing from the bash completions"
        );
    }
    let o = nsvlac(&["man"], None);
    assert_eq!(o.status.code(), Some(0));
    let page = text(&o.stdout);
    assert!(
        page.starts_with(".ie") || page.contains(".TH nsvlac"),
        "{page}"
    );
    assert!(
        page.contains("compile") && page.contains("\\-\\-color"),
        "{page}"
    );
    let dir = std::env::temp_dir().join(format!("nsvlac-man-{}", std::process::id()));
    let o = nsvlac(&["man", "--out", dir.to_str().unwrap()], None);
    assert_eq!(o.status.code(), Some(0));
    for page in [
        "nsvlac.1",
        "nsvlac-compile.1",
        "nsvlac-test.1",
        "nsvlac-lsp.1",
    ] {
        assert!(dir.join(page).is_file(), "{page}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn colours_follow_color_no_color_and_clicolor_force() {
    let run = |args: &[&str], env: &[(&str, &str)]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_nsvlac"));
        c.args(args)
            .current_dir(repo())
            .env_remove("NO_COLOR")
            .env_remove("CLICOLOR_FORCE");
        for (k, v) in env {
            c.env(k, v);
        }
        text(&c.output().unwrap().stderr)
    };
    let esc = |s: &str| s.contains('\u{1b}');
    let bad = ["compile", "plase the mug on the plate"];
    assert!(!esc(&run(&bad, &[])), "not a terminal: no colour");
    assert!(esc(&run(&bad, &[("CLICOLOR_FORCE", "1")])));
    assert!(!esc(&run(
        &bad,
        &[("CLICOLOR_FORCE", "1"), ("NO_COLOR", "1")]
    )));
    assert!(esc(&run(
        &["--color", "always", "compile", "plase the mug on the plate"],
        &[("NO_COLOR", "1")]
    )));
    assert!(!esc(&run(
        &["compile", "--color=never", "plase the mug on the plate"],
        &[("CLICOLOR_FORCE", "1")]
    )));
    // fmt's syntax errors too.
    let p = scratch("color", "bad.nsv", "type A: (\n");
    assert!(esc(&run(
        &["fmt", "--color", "always", p.to_str().unwrap()],
        &[]
    )));
    assert!(!esc(&run(
        &["fmt", p.to_str().unwrap()],
        &[("NO_COLOR", "1"), ("CLICOLOR_FORCE", "1")]
    )));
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
    assert!(
        v["plan"]["goal"].to_string().contains("plate_1"),
        "{}",
        v["plan"]["goal"]
    );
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
    assert_eq!(
        json(&o)["plan"]["steps"][0]["args"]["object"],
        "microwave_1"
    );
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

/// One line of a batch's output: an `nsvlac.compilation/1` document, valid against its
/// schema.
fn batch_json(s: &[u8]) -> serde_json::Value {
    common::json_stdout(s)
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
        let line = batch_json(got);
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
    assert_eq!(lines[0]["plan"]["version"], "nsvla.plan/1");
    assert_eq!(lines[0]["ok"], true);
    for l in &lines[1..] {
        assert!(l["plan"].is_null(), "{l}");
        assert_eq!(l["ok"], false, "{l}");
        assert!(!l["diagnostics"].as_array().unwrap().is_empty(), "{l}");
    }
    assert_eq!(lines[1]["diagnostics"][0]["code"], "E0001");
    assert_eq!(lines[1]["diagnostics"][0]["line"], 2);
    std::fs::remove_dir_all(&dir).ok();
}
