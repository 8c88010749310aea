//! `nsvlac schema [KIND] [--out DIR]`: the JSON Schemas of the `--format json` documents
//! (`output`), generated from the Rust types. Without `--out`, one schema (KIND) or all of
//! them as one JSON object by kind; with `--out DIR`, one file per kind,
//! `DIR/nsvlac.<kind>.schema.json` (the repository keeps them in `schema/`).

use super::output::{schema_of, Body};
use super::{fail, print_json, Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// One kind (`compilation`, `check`, `test`, `fmt`, `explain`, `devset`, `run`,
    /// `demos`, `train`, `finetune`, `eval`, `bench`, `usage`); default: every kind
    pub kind: Option<String>,
    /// Write `nsvlac.<kind>.schema.json` files to this directory instead of printing
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

fn entry<B: Body>() -> (&'static str, serde_json::Value) {
    (B::KIND, schema_of::<B>())
}

/// Every kind of `--format json` output and its schema, by kind name.
pub fn all() -> Vec<(&'static str, serde_json::Value)> {
    vec![
        entry::<super::Compilation>(),
        entry::<super::check_nsv::Checked>(),
        entry::<super::test::TestRun>(),
        entry::<super::fmt::Formatted>(),
        entry::<super::explain::Explained>(),
        entry::<super::devset::Devset>(),
        entry::<super::run::RunOutcome>(),
        entry::<super::demos::Recorded>(),
        entry::<super::train::Trained>(),
        entry::<super::finetune::Finetuned>(),
        entry::<super::eval::Evaluated>(),
        entry::<super::bench::Benchmark>(),
        entry::<super::UsageError>(),
    ]
}

/// The file name of a kind's schema.
pub fn file_name(kind: &str) -> String {
    format!("nsvlac.{kind}.schema.json")
}

pub fn run(args: Args) -> Exit {
    let mut schemas = all();
    if let Some(k) = &args.kind {
        schemas.retain(|(kind, _)| kind == k);
        if schemas.is_empty() {
            let kinds: Vec<&str> = all().iter().map(|(k, _)| *k).collect();
            let d = Diagnostic::new(Code::Usage, format!("no output kind `{k}`"))
                .with_help(format!("the kinds: {}", kinds.join(", ")));
            return fail::<super::UsageError>(d, Format::Text);
        }
    }
    match &args.out {
        None if args.kind.is_some() => print_json(&schemas[0].1),
        None => print_json(&serde_json::Value::Object(
            schemas
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
        )),
        Some(dir) => {
            if let Err(e) = std::fs::create_dir_all(dir) {
                let d = Diagnostic::new(
                    Code::IoWrite,
                    format!("cannot create `{}`: {e}", dir.display()),
                );
                return fail::<super::UsageError>(d, Format::Text);
            }
            for (kind, schema) in schemas {
                let path = dir.join(file_name(kind));
                let mut text = serde_json::to_string_pretty(&schema).unwrap_or_default();
                text.push('\n');
                if let Err(e) = nsvla_support::fs::write_atomic(&path, text.as_bytes()) {
                    let d = Diagnostic::new(
                        Code::IoWrite,
                        format!("cannot write `{}`: {e}", path.display()),
                    );
                    return fail::<super::UsageError>(d, Format::Text);
                }
            }
        }
    }
    Exit::Ok
}
