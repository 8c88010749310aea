//! Shared by the CLI tests: the one way to run the binary ([`nsvlac_in`]), scratch
//! directories, and the one way to read a `--format json` output. The output must be
//! exactly one JSON document, and it is validated against the schema of its kind
//! (`schema/nsvlac.<kind>.schema.json`, chosen by the document's `format`), so every test
//! that runs a command with `--format json` checks the contract.

#![allow(dead_code)]

pub mod lsp;

use serde_json::Value;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The repository root.
pub fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Run `nsvlac ARGS` in `dir` with `stdin` as its standard input (`NO_COLOR` set, and
/// `NSVLA_SEMANTIC=off`: the grammar route only; the semantic route is tested in
/// `tests/semantic_route.rs`).
pub fn nsvlac_in(dir: &Path, args: &[&str], stdin: impl AsRef<[u8]>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .env("NSVLA_SEMANTIC", "off")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let mut input = child.stdin.take().expect("stdin is piped");
    // A command that does not read its input closes the pipe early: not an error here.
    let _ = input.write_all(stdin.as_ref());
    drop(input);
    child.wait_with_output().expect("finishes")
}

/// [`nsvlac_in`] at the repository root.
pub fn nsvlac(args: &[&str], stdin: impl AsRef<[u8]>) -> Output {
    nsvlac_in(repo(), args, stdin)
}

/// Output bytes as text (lossy).
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A fresh, empty scratch directory for one test: `nsvlac-NAME-PID` in the temporary
/// directory (NAME unique among the tests of the workspace).
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nsvlac-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The codes of a document's own `diagnostics`, in order.
pub fn codes(doc: &Value) -> Vec<String> {
    doc["diagnostics"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|d| d["code"].as_str().unwrap_or("").to_string())
                .collect()
        })
        .unwrap_or_default()
}

/// [`json_stdout`] of a run; stderr is shown when stdout is not JSON at all.
pub fn json(o: &Output) -> Value {
    if serde_json::from_slice::<Value>(&o.stdout).is_err() {
        panic!(
            "stdout is not JSON:\n{}\nstderr:\n{}",
            text(&o.stdout),
            text(&o.stderr)
        )
    }
    json_stdout(&o.stdout)
}

/// The schema of `kind` as committed in `schema/`.
pub fn schema(kind: &str) -> Value {
    let path = repo()
        .join("schema")
        .join(format!("nsvlac.{kind}.schema.json"));
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("no schema for kind `{kind}` ({}): {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The violations of `doc` against its kind's schema (empty: valid).
pub fn violations(doc: &Value) -> Vec<String> {
    let Some(format) = doc["format"].as_str() else {
        return vec![format!("no `format` field: {doc}")];
    };
    let Some(kind) = format
        .strip_prefix("nsvlac.")
        .and_then(|r| r.strip_suffix("/1"))
    else {
        return vec![format!("`format` is not `nsvlac.<kind>/1`: {format}")];
    };
    let schema = schema(kind);
    let validator = jsonschema::validator_for(&schema)
        .unwrap_or_else(|e| panic!("the schema of `{kind}` does not compile: {e}"));
    validator
        .iter_errors(doc)
        .map(|e| format!("{} at `{}`", e, e.instance_path()))
        .collect()
}

/// Stdout of a `--format json` run: one JSON document, valid against its kind's schema.
pub fn json_stdout(stdout: &[u8]) -> Value {
    let text = String::from_utf8_lossy(stdout);
    let v: Value = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("stdout is not one JSON document ({e}): {text}"));
    let errors = violations(&v);
    assert!(
        errors.is_empty(),
        "stdout violates its schema: {errors:#?}\n{text}"
    );
    v
}
