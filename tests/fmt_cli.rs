//! `nsvlac fmt` through the real binary.

mod common;

use common::text;
use std::path::{Path, PathBuf};
use std::process::Output;

fn nsvlac(args: &[&str], dir: &Path) -> Output {
    common::nsvlac_in(dir, args, "")
}

fn scratch(name: &str) -> PathBuf {
    common::scratch(&format!("fmt-{name}"))
}

const UGLY: &str =
    "// kept\ntype  Cup :Thing\n\n\n\ncategory cup:Graspable{noun \"cup\" ,\"mug\"}\n";
const PRETTY: &str =
    "// kept\ntype Cup: Thing\n\ncategory cup: Graspable {\n  noun \"cup\", \"mug\"\n}\n";

#[test]
fn check_then_rewrite_then_check() {
    let d = scratch("rewrite");
    std::fs::write(d.join("a.nsv"), UGLY).unwrap();
    std::fs::write(d.join("b.nsv"), PRETTY).unwrap();

    let o = nsvlac(&["fmt", "--check", "a.nsv", "b.nsv"], &d);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert_eq!(text(&o.stdout), "a.nsv\n");
    assert_eq!(
        std::fs::read_to_string(d.join("a.nsv")).unwrap(),
        UGLY,
        "--check must not write"
    );

    let o = nsvlac(&["fmt", "a.nsv", "b.nsv"], &d);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(std::fs::read_to_string(d.join("a.nsv")).unwrap(), PRETTY);
    // No temporary files are left behind.
    let names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");

    let o = nsvlac(&["fmt", "--check", "a.nsv", "b.nsv"], &d);
    assert_eq!(o.status.code(), Some(0));
    assert!(o.stdout.is_empty());
}

#[test]
fn directories_are_searched_for_nsv_files() {
    let d = scratch("dirs");
    std::fs::create_dir_all(d.join("sub/deeper")).unwrap();
    std::fs::write(d.join("sub/deeper/x.nsv"), UGLY).unwrap();
    std::fs::write(d.join("sub/notes.txt"), UGLY).unwrap();
    let o = nsvlac(&["fmt", "--check", "."], &d);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        text(&o.stdout).trim_end(),
        Path::new(".")
            .join("sub/deeper/x.nsv")
            .display()
            .to_string()
    );
    let o = nsvlac(&["fmt", "sub"], &d);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(
        std::fs::read_to_string(d.join("sub/deeper/x.nsv")).unwrap(),
        PRETTY
    );
    assert_eq!(
        std::fs::read_to_string(d.join("sub/notes.txt")).unwrap(),
        UGLY
    );
}

#[test]
fn syntax_errors_are_rendered_and_the_file_is_kept() {
    let d = scratch("syntax");
    let bad = "type Cup: (Thing\ncategory cup: Graspable {\n";
    std::fs::write(d.join("bad.nsv"), bad).unwrap();
    std::fs::write(d.join("good.nsv"), UGLY).unwrap();
    let o = nsvlac(&["fmt", "bad.nsv", "good.nsv"], &d);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.contains("[E0701]") && err.contains("bad.nsv:1:11"),
        "{err}"
    );
    assert_eq!(err.matches("[E0701]").count(), 2, "{err}");
    assert_eq!(std::fs::read_to_string(d.join("bad.nsv")).unwrap(), bad);
    // The other file is still formatted.
    assert_eq!(std::fs::read_to_string(d.join("good.nsv")).unwrap(), PRETTY);
}

#[test]
fn io_errors_exit_2() {
    let d = scratch("io");
    let o = nsvlac(&["fmt", "missing.nsv"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("E0001") && text(&o.stderr).contains("cannot read `missing.nsv`"),
        "{}",
        text(&o.stderr)
    );
}

/// `--format json`: one `nsvlac.fmt/1` document, valid against its schema, with what
/// happened to each file.
#[test]
fn json_reports_each_file() {
    let d = scratch("json");
    std::fs::write(d.join("ugly.nsv"), "type  A :Thing\n").unwrap();
    std::fs::write(d.join("bad.nsv"), "type A: (\n").unwrap();
    let o = nsvlac(
        &[
            "fmt",
            "--format",
            "json",
            "ugly.nsv",
            "bad.nsv",
            "missing.nsv",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    let v = common::json_stdout(&o.stdout);
    assert_eq!(v["ok"], false);
    let files = v["files"].as_array().unwrap();
    let row = |i: usize| {
        (
            files[i]["file"].as_str().unwrap(),
            files[i]["changed"].as_bool().unwrap(),
            files[i]["written"].as_bool().unwrap(),
            files[i]["diagnostics"].as_array().unwrap().len(),
        )
    };
    assert_eq!(row(0), ("ugly.nsv", true, true, 0));
    assert_eq!(row(1).0, "bad.nsv");
    assert!(row(1).3 > 0);
    assert_eq!(row(2), ("missing.nsv", false, false, 1));
    assert_eq!(files[2]["diagnostics"][0]["code"], "E0001");
    assert_eq!(
        std::fs::read_to_string(d.join("ugly.nsv")).unwrap(),
        "type A: Thing\n"
    );
    assert_eq!(text(&o.stderr), "", "nothing on stderr in JSON mode");
}

#[test]
fn standard_input_to_standard_output() {
    let o = common::nsvlac(&["fmt", "-"], UGLY);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(text(&o.stdout), PRETTY);

    let o = common::nsvlac(&["fmt", "--check", "-"], UGLY);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(text(&o.stdout), "<stdin>\n");
}
