//! `nsvlac compile` and `nsvlac check` through the real binary: exit codes (0 ok, 1 input
//! errors, 2 usage or unreadable files), the JSON contract (one `nsvlac.compilation/1`
//! document: the plan IR document or `null`, every diagnostic; validated against its
//! schema), standard input as `-`, completions and the man page.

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
