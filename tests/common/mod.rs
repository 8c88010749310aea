//! Shared by the CLI tests: the one way to read a `--format json` output. The output must
//! be exactly one JSON document, and it is validated against the schema of its kind
//! (`schema/nsvlac.<kind>.schema.json`, chosen by the document's `format`), so every test
//! that runs a command with `--format json` checks the contract.

#![allow(dead_code)]

use serde_json::Value;
use std::io::Write as _;
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// The repository root.
pub fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Run `nsvlac ARGS` in `dir` with `stdin` as its standard input (`NO_COLOR` set).
pub fn nsvlac_in(dir: &Path, args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nsvlac"))
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let mut input = child.stdin.take().expect("stdin is piped");
    // A command that does not read its input closes the pipe early: not an error here.
    let _ = input.write_all(stdin.as_bytes());
    drop(input);
    child.wait_with_output().expect("finishes")
}

/// [`nsvlac_in`] at the repository root.
pub fn nsvlac(args: &[&str], stdin: &str) -> Output {
    nsvlac_in(repo(), args, stdin)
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
