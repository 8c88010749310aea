//! Regression tests for issue #17 (hostile or careless input), through the real binary:
//! ill-typed external plans (1), deeply nested BDDL (2), many ignored characters (3),
//! terminal escapes in the input (4), `fmt` and the files it replaces (6), files that are
//! not UTF-8 and byte-order marks (8).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn nsvlac_in(dir: &Path, args: &[&str], stdin: &[u8]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let mut input = child.stdin.take().unwrap();
    // A child that exits early closes its end: a broken pipe is not the test's failure.
    let _ = input.write_all(stdin);
    drop(input);
    child.wait_with_output().expect("finishes")
}

fn nsvlac(args: &[&str], stdin: &[u8]) -> Output {
    nsvlac_in(repo(), args, stdin)
}

fn text(o: &[u8]) -> String {
    String::from_utf8_lossy(o).into_owned()
}

fn codes(o: &Output) -> Vec<String> {
    let v: serde_json::Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", text(&o.stdout)));
    v["diagnostics"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|d| d["code"].as_str().unwrap_or("").to_string())
                .collect()
        })
        .unwrap_or_default()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nsvlac-rel-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The ill-typed steps the issue found accepted: (op, args as JSON, .nsv step).
const ILL_TYPED: &[(&str, &str, &str)] = &[
    ("open", r#"{"object": "plate_1"}"#, "open plate_1"),
    ("pick", r#"{"object": "microwave_1"}"#, "pick microwave_1"),
    (
        "pick",
        r#"{"object": "kitchen_table"}"#,
        "pick kitchen_table",
    ),
    ("turn_on", r#"{"object": "plate_1"}"#, "turn_on plate_1"),
    (
        "place_in",
        r#"{"object": "porcelain_mug_1", "container": "plate_1"}"#,
        "place_in porcelain_mug_1 plate_1",
    ),
];

#[test]
fn ill_typed_plans_are_refused_with_e0301_in_every_form_as_in_nsv() {
    for (op, args, nsv_step) in ILL_TYPED {
        let pick = if *op == "place_in" {
            r#"{"op": "pick", "args": {"object": "porcelain_mug_1"}}, "#
        } else {
            ""
        };
        let pick_doc = pick.replace("}}, ", r#"}, "pre": [], "effects": []}, "#);
        let strict = format!(r#"[{pick}{{"op": "{op}", "args": {args}}}]"#);
        let document = format!(
            r#"{{"version": "nsvla.plan/1", "instruction": "", "scene": "kitchen", "steps": [{pick_doc}{{"op": "{op}", "args": {args}, "pre": [], "effects": []}}], "goal": []}}"#
        );
        for plan in [&strict, &document] {
            let o = nsvlac(
                &["check", "--plan", "-", "--format", "json"],
                plan.as_bytes(),
            );
            assert_eq!(o.status.code(), Some(1), "{plan}: {}", text(&o.stdout));
            assert_eq!(codes(&o), ["E0301"], "{plan}");
        }
        let d = scratch("typed");
        let file = d.join("p.nsv");
        let pick = if *op == "place_in" {
            "  pick porcelain_mug_1\n"
        } else {
            ""
        };
        std::fs::write(&file, format!("plan p {{\n{pick}  {nsv_step}\n}}\n")).unwrap();
        let o = nsvlac(&["check", file.to_str().unwrap(), "--format", "json"], b"");
        assert_eq!(o.status.code(), Some(1), "{nsv_step}");
        assert!(text(&o.stdout).contains("E0301"), "{}", text(&o.stdout));
    }
}

#[test]
fn run_refuses_an_ill_typed_plan_before_simulating_it() {
    let d = scratch("run-typed");
    let plan = d.join("plan.json");
    std::fs::write(&plan, r#"[{"op": "open", "args": {"object": "plate_1"}}]"#).unwrap();
    let o = nsvlac(&["run", "--plan", plan.to_str().unwrap()], b"");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("E0301"), "{}", text(&o.stderr));
}

fn deep_scene(dir: &Path, name: &str, goal: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(
        &p,
        format!(
            "(define (problem deep)\n (:domain robosuite)\n (:language put the bowl on the plate)\n \
             (:objects akita_black_bowl_1 - akita_black_bowl plate_1 - plate)\n (:goal {goal})\n)\n"
        ),
    )
    .unwrap();
    p
}

#[test]
fn deeply_nested_bddl_is_refused_with_e0611_not_a_stack_overflow() {
    let d = scratch("deep");
    let parens = deep_scene(&d, "parens.bddl", &"(".repeat(200_000));
    let ands = deep_scene(
        &d,
        "ands.bddl",
        &format!(
            "{}(On a b){}",
            "(And ".repeat(1_000_000),
            ")".repeat(1_000_000)
        ),
    );
    for scene in [&parens, &ands] {
        let o = nsvlac(
            &[
                "compile",
                "--scene",
                scene.to_str().unwrap(),
                "--format",
                "json",
                "put the bowl on the plate",
            ],
            b"",
        );
        assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
        assert!(codes(&o).contains(&"E0611".to_string()), "{:?}", codes(&o));
    }
    let o = nsvlac(
        &[
            "run",
            "--scene",
            ands.to_str().unwrap(),
            "put the bowl on the plate",
        ],
        b"",
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("E0611"));
}

#[test]
fn thirty_kilobytes_of_ignored_characters_give_one_warning_in_linear_output() {
    let instruction = format!("put the mug on the plate {}", "@ ".repeat(15_000));
    let start = Instant::now();
    let o = nsvlac(&["compile", &instruction], b"");
    let took = start.elapsed();
    let err = text(&o.stderr);
    assert_eq!(
        err.matches("[W0101]").count(),
        1,
        "{}",
        &err[..err.len().min(2000)]
    );
    assert!(
        err.contains("and 14997 more"),
        "{}",
        &err[..err.len().min(2000)]
    );
    // Before: 100 MB for 10 KB. Now a few lines, each at most the instruction long.
    assert!(err.len() < 20 * instruction.len(), "{} bytes", err.len());
    assert!(took < Duration::from_secs(10), "{took:?}");
    let o = nsvlac(&["compile", "--format", "json", &instruction], b"");
    assert!(o.stdout.len() + o.stderr.len() < 4_000_000);
}

#[test]
fn terminal_escapes_in_an_instruction_are_shown_not_sent() {
    let o = nsvlac(
        &["compile", "put the mug \u{1b}]0;x\u{7} on the plate"],
        b"",
    );
    let err = text(&o.stderr);
    assert!(!err.contains('\u{1b}') && !err.contains('\u{7}'), "{err:?}");
    assert!(err.contains('\u{241b}'), "{err}");
    // JSON keeps the data, escaped by the serializer.
    let o = nsvlac(
        &[
            "compile",
            "--format",
            "json",
            "put the mug \u{1b}]0;x\u{7} on the plate",
        ],
        b"",
    );
    let all = [o.stdout, o.stderr].concat();
    assert!(!all.contains(&0x1b), "raw ESC in JSON output");
    assert!(text(&all).contains("\\u001b"));
}

const UGLY: &str = "type  Cup :Thing\n";
const PRETTY: &str = "type Cup: Thing\n";

#[test]
fn fmt_writes_through_a_symlink_and_keeps_the_link() {
    let d = scratch("fmt-link");
    std::fs::write(d.join("real.nsv"), UGLY).unwrap();
    std::os::unix::fs::symlink("real.nsv", d.join("link.nsv")).unwrap();
    let o = nsvlac_in(&d, &["fmt", "link.nsv"], b"");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let meta = std::fs::symlink_metadata(d.join("link.nsv")).unwrap();
    assert!(
        meta.file_type().is_symlink(),
        "the link was replaced by a file"
    );
    assert_eq!(std::fs::read_to_string(d.join("real.nsv")).unwrap(), PRETTY);
}

#[test]
fn fmt_refuses_read_only_and_hard_linked_files_and_leaves_no_temporary_file() {
    use std::os::unix::fs::PermissionsExt;
    let d = scratch("fmt-refuse");
    std::fs::write(d.join("ro.nsv"), UGLY).unwrap();
    std::fs::set_permissions(d.join("ro.nsv"), std::fs::Permissions::from_mode(0o444)).unwrap();
    std::fs::write(d.join("a.nsv"), UGLY).unwrap();
    std::fs::hard_link(d.join("a.nsv"), d.join("b.nsv")).unwrap();
    for (file, says) in [("ro.nsv", "read-only"), ("a.nsv", "hard links")] {
        let o = nsvlac_in(&d, &["fmt", file], b"");
        assert_eq!(o.status.code(), Some(2), "{file}");
        let err = text(&o.stderr);
        assert!(err.contains("E0002") && err.contains(says), "{file}: {err}");
        assert_eq!(std::fs::read_to_string(d.join(file)).unwrap(), UGLY);
    }
    let mut left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["a.nsv", "b.nsv", "ro.nsv"]);
}

#[test]
fn fmt_keeps_the_owner_of_a_file_it_rewrites() {
    use std::os::unix::fs::MetadataExt;
    let d = scratch("fmt-owner");
    let p = d.join("a.nsv");
    std::fs::write(&p, UGLY).unwrap();
    let mine = std::fs::metadata(&p).unwrap();
    // As root (CI), the file belongs to someone else, as a user's file would.
    let (uid, gid) = if mine.uid() == 0 {
        (4242, 4343)
    } else {
        (mine.uid(), mine.gid())
    };
    std::os::unix::fs::chown(&p, Some(uid), Some(gid)).unwrap();
    let o = nsvlac_in(&d, &["fmt", "a.nsv"], b"");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let m = std::fs::metadata(&p).unwrap();
    assert_eq!((m.uid(), m.gid()), (uid, gid));
    assert_eq!(std::fs::read_to_string(&p).unwrap(), PRETTY);
}

#[test]
fn a_file_that_is_not_utf8_is_bad_input_and_a_bom_is_accepted() {
    let d = scratch("utf8");
    std::fs::write(d.join("latin1.nsv"), b"// caf\xe9\ntype Cup: Thing\n").unwrap();
    std::fs::write(d.join("bom.nsv"), b"\xef\xbb\xbftype Cup: Thing\n").unwrap();
    let bddl = std::fs::read(repo().join("compiler/tests/fixtures/compile/shelf.bddl")).unwrap();
    let mut latin1_bddl = b"; caf\xe9\n".to_vec();
    latin1_bddl.extend(&bddl);
    std::fs::write(d.join("latin1.bddl"), latin1_bddl).unwrap();
    for args in [
        &["check", "latin1.nsv"][..],
        &["fmt", "latin1.nsv"],
        &["fmt", "--check", "latin1.nsv"],
        &[
            "compile",
            "--scene",
            "latin1.bddl",
            "put the mug on the plate",
        ],
        &["check", "--plan", "-"],
    ] {
        let o = nsvlac_in(
            &d,
            args,
            b"[{\"op\": \"pick\", \"args\": {\"object\": \"mug\xe9\"}}]",
        );
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains("E0004"),
            "{args:?}: {}",
            text(&o.stderr)
        );
    }
    let o = nsvlac_in(&d, &["check", "bom.nsv"], b"");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = nsvlac_in(&d, &["fmt", "--check", "bom.nsv"], b"");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}
