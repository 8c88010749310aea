//! The `--format json` contract (`src/cmd/output.rs`): the committed schemas are the ones
//! the Rust types generate, and every sub-command prints exactly one JSON document valid
//! against its kind's schema on its error paths (usage errors clap finds, unreadable
//! files, bad input) as well as on success; `ok` and the exit code agree. A closed stdout
//! ends a command quietly.

mod common;

use common::{json_stdout, nsvlac, repo};
use std::process::{Command, Stdio};

fn scratch(name: &str) -> std::path::PathBuf {
    common::scratch(&format!("contract-{name}"))
}

#[test]
fn the_committed_schemas_are_the_generated_ones() {
    let dir = scratch("schemas");
    let o = nsvlac(&["schema", "--out", dir.to_str().unwrap()], "");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut generated: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    generated.sort();
    let mut committed: Vec<String> = std::fs::read_dir(repo().join("schema"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".schema.json"))
        .collect();
    committed.sort();
    assert_eq!(generated, committed, "run `nsvlac schema --out schema`");
    for f in &generated {
        let want = std::fs::read_to_string(dir.join(f)).unwrap();
        let have = std::fs::read_to_string(repo().join("schema").join(f)).unwrap();
        assert!(
            want == have,
            "schema/{f} is out of date: run `nsvlac schema --out schema`"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// One error path: the command line, its standard input, the expected exit code and the
/// kind of document it must print.
struct Case {
    args: Vec<String>,
    stdin: &'static str,
    exit: i32,
    kind: &'static str,
}

fn case(args: &[&str], stdin: &'static str, exit: i32, kind: &'static str) -> Case {
    Case {
        args: args.iter().map(|s| s.to_string()).collect(),
        stdin,
        exit,
        kind,
    }
}

/// One LIBERO task file (a suite of one).
const ONE_TASK: &str = "tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl";

#[test]
fn every_sub_command_prints_one_valid_document_on_its_error_paths() {
    let dir = scratch("errors");
    let missing = dir.join("missing");
    let missing = missing.to_str().unwrap();
    let bad_nsv = dir.join("bad.nsv");
    std::fs::write(&bad_nsv, "type A: Thign\n").unwrap();
    let bad_nsv = bad_nsv.to_str().unwrap();
    let syntax = dir.join("syntax.nsv");
    std::fs::write(&syntax, "type A: (\n").unwrap();
    let syntax = syntax.to_str().unwrap();
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let empty = empty.to_str().unwrap();
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let cases = vec![
        // Command lines clap rejects, in every sub-command.
        case(&["compile", "--bogus", "--format", "json"], "", 2, "usage"),
        case(&["check", "--scene", "--format=json"], "", 2, "usage"),
        case(&["test", "--format", "json", "--filter"], "", 2, "usage"),
        case(&["fmt", "--format", "json"], "", 2, "usage"),
        case(
            &["explain", "--format", "json", "E0401", "E0402"],
            "",
            2,
            "usage",
        ),
        case(
            &["devset", "--format", "json", "--root", "."],
            "",
            2,
            "usage",
        ),
        case(&["run", "--seed", "x", "--format", "json"], "", 2, "usage"),
        case(&["demos", "--format", "json"], "", 2, "usage"),
        case(&["train", "--format", "json"], "", 2, "usage"),
        case(&["eval", "--format", "json"], "", 2, "usage"),
        case(
            &["bench", "sim", "--steps", "-1", "--format", "json"],
            "",
            2,
            "usage",
        ),
        case(&["nonsense", "--format", "json"], "", 2, "usage"),
        // compile
        case(
            &["compile", "--format", "json", "plase the mug on the plate"],
            "",
            1,
            "compilation",
        ),
        case(
            &["compile", "--format", "json", "--scene", missing, "open it"],
            "",
            2,
            "compilation",
        ),
        case(
            &["compile", "--format", "json", "-", "--scene", "-"],
            "",
            2,
            "compilation",
        ),
        case(
            &[
                "compile",
                "--format",
                "json",
                "--scene",
                "-",
                "pick up the bowl",
            ],
            "(define",
            1,
            "compilation",
        ),
        // check
        case(&["check", "--format", "json"], "", 2, "check"),
        case(&["check", "--format", "json", missing], "", 2, "check"),
        case(&["check", "--format", "json", bad_nsv], "", 1, "check"),
        case(
            &["check", "--format", "json", "--plan", "-"],
            "{ not json",
            1,
            "compilation",
        ),
        case(
            &["check", "--format", "json", "--plan", missing],
            "",
            2,
            "compilation",
        ),
        case(
            &["check", "--format", "json", "--plan", "-", bad_nsv],
            "",
            2,
            "compilation",
        ),
        // test
        case(&["test", "--format", "json", missing], "", 2, "test"),
        case(&["test", "--format", "json", empty], "", 2, "test"),
        case(&["test", "--format", "json", bad_nsv], "", 1, "test"),
        case(
            &["test", "--format", "json", "-"],
            "test \"t\" {\n  compile \"open the microwave\"\n  expect ops close\n}\n",
            1,
            "test",
        ),
        // fmt
        case(&["fmt", "--format", "json", missing], "", 2, "fmt"),
        case(&["fmt", "--format", "json", syntax], "", 1, "fmt"),
        // explain
        case(&["explain", "--format", "json", "E9999"], "", 2, "explain"),
        // devset
        case(&["devset", "--format", "json", missing], "", 2, "devset"),
        case(
            &["devset", "--format", "json", "--suite", "-"],
            "{ not a suite",
            2,
            "devset",
        ),
        // run
        case(
            &["run", "--format", "json", "--scene", missing],
            "",
            2,
            "run",
        ),
        case(
            &["run", "--format", "json", "plase the mug on the plate"],
            "",
            1,
            "run",
        ),
        case(
            &["run", "--format", "json", "--plan", missing],
            "",
            2,
            "run",
        ),
        case(
            &[
                "run",
                "--format",
                "json",
                "--set",
                "nonsense=1",
                "open the microwave",
            ],
            "",
            2,
            "run",
        ),
        case(
            &[
                "run",
                "--format",
                "json",
                "--solver",
                "learned",
                "open the microwave",
            ],
            "",
            2,
            "run",
        ),
        case(
            &[
                "run",
                "--format",
                "json",
                "--policy",
                missing,
                "open the microwave",
            ],
            "",
            1,
            "run",
        ),
        // demos
        case(
            &[
                "demos", "--scenes", missing, "--out", out, "--format", "json",
            ],
            "",
            2,
            "demos",
        ),
        case(
            &["demos", "--scenes", empty, "--out", out, "--format", "json"],
            "",
            2,
            "demos",
        ),
        case(
            &[
                "demos",
                "--format",
                "json",
                "--scenes",
                "tests/libero",
                "--out",
                out,
                "--noise=-1",
            ],
            "",
            2,
            "demos",
        ),
        // train
        case(
            &[
                "train", "--format", "json", "--demos", missing, "--out", out,
            ],
            "",
            1,
            "train",
        ),
        case(
            &[
                "train", "--format", "json", "--demos", empty, "--out", out, "--config", missing,
            ],
            "",
            2,
            "train",
        ),
        case(
            &[
                "train", "--format", "json", "--demos", empty, "--out", out, "--config", "-",
            ],
            "{\"epochs\": \"many\"}",
            1,
            "train",
        ),
        // compile --batch: an unreadable batch file is one failed document (its one line)
        case(&["compile", "--batch", missing], "", 2, "compilation"),
        // finetune
        case(
            &["finetune", "--format", "json", "--out", out],
            "",
            2,
            "usage",
        ),
        case(
            &[
                "finetune", "--format", "json", "--suite", missing, "--policy", missing, "--out",
                out,
            ],
            "",
            // E0958, as eval's.
            1,
            "finetune",
        ),
        case(
            &[
                "finetune", "--format", "json", "--suite", ONE_TASK, "--policy", missing, "--out",
                out,
            ],
            "",
            1,
            "finetune",
        ),
        case(
            &[
                "finetune", "--format", "json", "--suite", ONE_TASK, "--policy", missing, "--out",
                out, "--config", missing,
            ],
            "",
            2,
            "finetune",
        ),
        case(
            &[
                "finetune", "--format", "json", "--suite", ONE_TASK, "--policy", missing, "--out",
                out, "--config", "-",
            ],
            "{\"group\": \"many\"}",
            1,
            "finetune",
        ),
        // eval
        case(
            &["eval", "--format", "json", "--suite", missing, "--expert"],
            "",
            // E0958 (the suite could not be loaded) is an input error today, not I/O.
            1,
            "eval",
        ),
        case(
            &[
                "eval",
                "--format",
                "json",
                "--suite",
                "tests/libero",
                "--policy",
                missing,
            ],
            "",
            1,
            "eval",
        ),
        // bench
        case(
            &["bench", "policy", "--format", "json", "--task", missing],
            "",
            2,
            "bench",
        ),
        case(
            &["bench", "expert", "--format", "json", "--suite", missing],
            "",
            2,
            "bench",
        ),
        case(
            &["bench", "compile", "--format", "json", "--suite", empty],
            "",
            2,
            "bench",
        ),
        case(
            &["bench", "sim", "--format", "json", "--set", "nonsense=1"],
            "",
            2,
            "bench",
        ),
    ];
    let mut failures = Vec::new();
    for c in &cases {
        let args: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let o = nsvlac(&args, c.stdin);
        let shown = format!("nsvlac {}", args.join(" "));
        let code = o.status.code();
        if code != Some(c.exit) {
            failures.push(format!(
                "{shown}: exit {code:?}, expected {}; stderr: {}",
                c.exit,
                String::from_utf8_lossy(&o.stderr)
            ));
            continue;
        }
        let doc = match std::panic::catch_unwind(|| json_stdout(&o.stdout)) {
            Ok(d) => d,
            Err(_) => {
                failures.push(format!(
                    "{shown}: stdout is not a valid document: {}",
                    String::from_utf8_lossy(&o.stdout)
                ));
                continue;
            }
        };
        if doc["format"] != format!("nsvlac.{}/1", c.kind) {
            failures.push(format!(
                "{shown}: format {}, expected nsvlac.{}/1",
                doc["format"], c.kind
            ));
        }
        if doc["ok"] != false {
            failures.push(format!("{shown}: ok is {}", doc["ok"]));
        }
        // A failing plan test is a failure of the run, not a diagnostic.
        let has_error = doc.to_string().contains("\"severity\":\"error\"")
            || doc["failed"].as_u64().is_some_and(|n| n > 0);
        if !has_error {
            failures.push(format!("{shown}: no error diagnostic in {doc}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn successful_documents_validate_and_say_ok() {
    for args in [
        vec!["compile", "--format", "json", "put the mug on the plate"],
        vec!["explain", "--format", "json", "E0401"],
        vec!["explain", "--format", "json", "--list"],
        vec!["test", "--format", "json", "examples/01_first_test.nsv"],
        vec!["check", "--format", "json", "examples/03_closed_drawer.nsv"],
    ] {
        let o = nsvlac(&args, "");
        let doc = json_stdout(&o.stdout);
        let ok = o.status.code() == Some(0);
        assert_eq!(doc["ok"], ok, "nsvlac {}: {doc}", args.join(" "));
    }
    let o = nsvlac(&["fmt", "--format", "json", "-"], "type  A: Thing\n");
    assert_eq!(o.status.code(), Some(0));
    let doc = json_stdout(&o.stdout);
    assert_eq!(doc["files"][0]["text"], "type A: Thing\n");
    assert_eq!(doc["files"][0]["changed"], true);
    // `--check` of an unformatted input fails without an error diagnostic: the file is
    // listed as changed.
    let o = nsvlac(
        &["fmt", "--format", "json", "--check", "-"],
        "type  A: Thing\n",
    );
    assert_eq!(o.status.code(), Some(1));
    let doc = json_stdout(&o.stdout);
    assert_eq!(
        (
            &doc["ok"],
            &doc["files"][0]["changed"],
            &doc["files"][0]["text"]
        ),
        (&false.into(), &true.into(), &serde_json::Value::Null)
    );
}

#[test]
fn a_closed_stdout_ends_a_command_quietly() {
    for args in [
        vec!["compile", "--format", "json", "put the mug on the plate"],
        vec!["explain", "--list"],
        vec!["test", "examples/01_first_test.nsv"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_nsvlac"))
            .args(&args)
            .current_dir(repo())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes away before anything is written (as `| head -c 0` would).
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            o.status.code(),
            Some(0),
            "nsvlac {}: {stderr}",
            args.join(" ")
        );
        assert!(
            !stderr.contains("E0099") && !stderr.contains("Broken pipe"),
            "{stderr}"
        );
    }
}

#[test]
fn head_c_1_of_the_readme_compile_prints_no_internal_error() {
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "'{}' compile --format json 'put the mug on the plate' | head -c 1",
            env!("CARGO_BIN_EXE_nsvlac")
        ))
        .current_dir(repo())
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&o.stdout), "{");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !stderr.contains("E0099") && !stderr.contains("internal error"),
        "{stderr}"
    );
}
