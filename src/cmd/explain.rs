//! `nsvlac explain [CODE] [--list [--markdown]]`: what a diagnostic code means.
//! `--format json` prints one `nsvlac.explain/1` document with the code (or every code).

use super::output::{Body, Document};
use super::{fail, write_stdout, Exit, Format};
use nsvla_compiler::diag::{codes, Code, Diagnostic, Sources};

#[derive(clap::Args)]
pub struct Args {
    /// The code to explain, e.g. E0201
    code: Option<String>,
    /// List every code
    #[arg(long)]
    list: bool,
    /// With --list: print the table as Markdown (the content of compiler/CODES.md)
    #[arg(long, requires = "list", conflicts_with = "format")]
    markdown: bool,
    /// Output format: text, or one `nsvlac.explain/1` JSON document
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

/// `nsvlac.explain/1`: diagnostic codes and what they mean.
#[derive(serde::Serialize, schemars::JsonSchema, Default)]
pub struct Explained {
    pub codes: Vec<CodeInfo>,
}

impl Body for Explained {
    const KIND: &'static str = "explain";
    const ABOUT: &'static str =
        "`nsvlac explain`: the code asked about, or every code with --list.";
}

#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct CodeInfo {
    pub code: String,
    /// The severity a diagnostic of this code has by default.
    pub severity: String,
    pub summary: String,
}

fn info(c: Code) -> CodeInfo {
    CodeInfo {
        code: c.as_str().to_string(),
        severity: serde_json::to_value(c.default_severity())
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default(),
        summary: c.summary().to_string(),
    }
}

pub fn run(args: Args) -> Exit {
    let codes: Vec<Code> = if args.list || args.code.is_none() {
        Code::ALL.to_vec()
    } else {
        let code = args.code.clone().unwrap_or_default();
        match Code::parse(&code) {
            Some(c) => vec![c],
            None => {
                let d = Diagnostic::new(Code::Usage, format!("unknown diagnostic code `{code}`"))
                    .with_help("`nsvlac explain --list` lists every code");
                return fail::<Explained>(d, args.format);
            }
        }
    };
    match args.format {
        Format::Json => {
            let body = Explained {
                codes: codes.into_iter().map(info).collect(),
            };
            Document::new(true, &[], &Sources::new(), body).print();
        }
        Format::Text if args.markdown => write_stdout(codes::markdown_table().as_bytes()),
        Format::Text if codes.len() == 1 => {
            write_stdout(format!("{}: {}\n", codes[0].as_str(), codes[0].summary()).as_bytes())
        }
        Format::Text => {
            let mut out = String::new();
            for c in codes {
                out.push_str(&format!("{}  {}\n", c.as_str(), c.summary()));
            }
            write_stdout(out.as_bytes());
        }
    }
    Exit::Ok
}
