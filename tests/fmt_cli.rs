//! `nsvlac fmt` through the real binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn nsvlac(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("runs")
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nsvlac-fmt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const UGLY: &str =
    "// kept\ntype  Cup :Thing\n\n\n\ncategory cup:Graspable{noun \"cup\" ,\"mug\"}\n";
const PRETTY: &str =
    "// kept\ntype Cup: Thing\n\ncategory cup: Graspable {\n  noun \"cup\", \"mug\"\n}\n";

fn text(o: &[u8]) -> String {
    String::from_utf8_lossy(o).into_owned()
}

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

#[test]
fn standard_input_to_standard_output() {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .args(["fmt", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(UGLY.as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(text(&o.stdout), PRETTY);

    let mut child = Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .args(["fmt", "--check", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(UGLY.as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(text(&o.stdout), "<stdin>\n");
}
