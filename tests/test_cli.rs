//! `nsvlac test` through the real binary: the examples pass (so CI keeps them true), a
//! failing test file fails with diffs and exit 1, `--format json`, usage errors.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

fn nsvlac(args: &[&str], dir: &Path) -> Output {
    common::nsvlac_in(dir, args, "")
}

fn root() -> PathBuf {
    common::repo().to_path_buf()
}

fn tmp(name: &str) -> PathBuf {
    common::scratch(&format!("test-cli-{name}"))
}

fn stdout(o: &Output) -> String {
    common::text(&o.stdout)
}

#[test]
fn the_examples_pass_and_are_formatted() {
    let out = nsvlac(&["test", "examples/"], &root());
    let text = stdout(&out);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let last = text.lines().last().unwrap_or_default();
    let (passed, rest) = last.split_once(" passed, ").expect("closing line");
    assert_eq!(rest, "0 failed", "{last}");
    let passed: usize = passed.parse().unwrap();
    let files = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "nsv")
        })
        .count();
    assert!(files >= 12, "{files} example files");
    assert!(passed >= files, "{passed} tests in {files} files");
    let ok_lines = text.lines().filter(|l| l.starts_with("ok ")).count();
    assert_eq!(ok_lines, passed, "{text}");

    // With no path, `examples/` is tested.
    let out = nsvlac(&["test"], &root());
    assert_eq!(stdout(&out).lines().last(), Some(last));

    let fmt = nsvlac(&["fmt", "--check", "examples/"], &root());
    assert_eq!(fmt.status.code(), Some(0), "unformatted: {}", stdout(&fmt));
}

const FAILING: &str = r#"plan mug_on_plate {
  pick porcelain_mug_1
  place_on porcelain_mug_1 plate_1
}

test "passes" {
  compile "put the mug on the plate"
  expect plan mug_on_plate
}

test "wrong ops" {
  compile "put the mug in the basket"
  expect ops pick, place_on
}

test "wrong code" {
  compile "put the mug on the plate"
  expect error E0201
}
"#;

#[test]
fn a_failing_test_fails_with_a_diff() {
    let dir = tmp("failing");
    std::fs::write(dir.join("failing.nsv"), FAILING).unwrap();
    let out = nsvlac(&["test", "failing.nsv"], &dir);
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "ok     failing.nsv:6  passes");
    assert_eq!(lines[1], "FAILED failing.nsv:11  wrong ops");
    assert_eq!(lines[2], "FAILED failing.nsv:16  wrong code");
    assert!(
        text.contains("line 13: the ops differ (- expected, + actual)"),
        "{text}"
    );
    assert!(text.contains("    - place_on\n    + place_in\n"), "{text}");
    assert!(
        text.contains("line 18: no error E0201 was reported"),
        "{text}"
    );
    assert_eq!(lines.last(), Some(&"1 passed, 2 failed"));

    let out = nsvlac(&["test", "--format", "json", "."], &dir);
    assert_eq!(out.status.code(), Some(1));
    let v = common::json_stdout(&out.stdout);
    assert_eq!(v["passed"], 1);
    assert_eq!(v["failed"], 2);
    let t = &v["files"][0]["tests"][1];
    assert_eq!(t["name"], "wrong ops");
    assert_eq!(t["passed"], false);
    assert_eq!(t["failures"][0]["kind"], "ops");
    assert_eq!(
        t["failures"][0]["expected"],
        serde_json::json!(["pick", "place_on"])
    );
    assert_eq!(
        t["failures"][0]["actual"],
        serde_json::json!(["pick", "place_in"])
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_file_with_errors_fails_and_imports_are_relative_to_it() {
    let dir = tmp("errors");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::copy(
        root().join("tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl"),
        dir.join("task.bddl"),
    )
    .unwrap();
    std::fs::write(
        dir.join("sub/imports.nsv"),
        "scene \"../task.bddl\"\ntest \"own instruction\" {\n  compile \"put the bowl on the plate\"\n  expect goal On(akita_black_bowl_1, plate_1)\n}\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("broken.nsv"),
        "plan p {\n  pik porcelain_mug_1\n}\n",
    )
    .unwrap();
    let out = nsvlac(&["test", "."], &dir);
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("FAILED ./broken.nsv (the file has errors)"),
        "{text}"
    );
    assert!(text.contains("E0810"), "{text}");
    assert!(
        text.contains("ok     ./sub/imports.nsv:2  own instruction"),
        "{text}"
    );
    assert_eq!(text.lines().last(), Some("1 passed, 1 failed"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn usage_errors_exit_2() {
    let dir = tmp("usage");
    let out = nsvlac(&["test", "no/such/file.nsv"], &dir);
    assert_eq!(out.status.code(), Some(2));
    let out = nsvlac(&["test", "."], &dir);
    assert_eq!(out.status.code(), Some(2), "no .nsv files");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--filter` runs only the tests whose name contains the pattern; `--format junit` is a
/// JUnit report CI systems read; `-` is a file read from standard input.
#[test]
fn filter_junit_and_standard_input() {
    let out = nsvlac(&["test", "--filter", "drawer", "examples/"], &root());
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}");
    let ran: Vec<&str> = text.lines().filter(|l| l.starts_with("ok ")).collect();
    assert!(
        !ran.is_empty() && ran.iter().all(|l| l.contains("drawer")),
        "{text}"
    );
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[lines.len() - 2].ends_with(" filtered out"), "{text}");
    assert_eq!(
        lines.last().unwrap(),
        &format!("{} passed, 0 failed", ran.len())
    );

    let dir = tmp("junit");
    std::fs::write(
        dir.join("t.nsv"),
        "test \"fine\" {\n  compile \"open the microwave\"\n  expect ops open\n}\ntest \"a <wrong> one\" {\n  compile \"open the microwave\"\n  expect ops close\n}\n",
    )
    .unwrap();
    let out = nsvlac(&["test", "--format", "junit", "t.nsv"], &dir);
    assert_eq!(out.status.code(), Some(1));
    let xml = stdout(&out);
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"nsvlac test\" tests=\"2\" failures=\"1\">"), "{xml}");
    assert!(
        xml.contains("<testsuite name=\"t.nsv\" tests=\"2\" failures=\"1\">"),
        "{xml}"
    );
    assert!(
        xml.contains("<testcase name=\"fine\" classname=\"t.nsv\" file=\"t.nsv\" line=\"1\"/>"),
        "{xml}"
    );
    assert!(
        xml.contains("<testcase name=\"a &lt;wrong&gt; one\""),
        "{xml}"
    );
    assert!(
        xml.contains("<failure message=\"the ops differ (- expected, + actual)\">"),
        "{xml}"
    );
    assert!(xml.trim_end().ends_with("</testsuites>"), "{xml}");

    let text = std::fs::read_to_string(dir.join("t.nsv")).unwrap();
    let out = common::nsvlac_in(&dir, &["test", "--filter", "fine", "-"], &text);
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(text.contains("ok     <stdin>:1  fine"), "{text}");
    assert!(
        text.ends_with("1 filtered out\n1 passed, 0 failed\n"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
