use super::{eprint_diagnostics, exit_for, load_scene, Exit, Format};
use nsvla_compiler::diag::render;
use nsvla_compiler::driver::Session;
use nsvla_compiler::ir::text::plan_text;
use std::io::Read;

#[derive(clap::Args)]
pub struct Args {
    /// The instruction to compile; `-` reads it from standard input. With a BDDL scene and
    /// no instruction, the file's own `(:language ...)` is compiled.
    pub instruction: Option<String>,
    /// Scene to ground in: a LIBERO .bddl task file or a .nsv file (default: stdlib's kitchen)
    #[arg(long)]
    pub scene: Option<std::path::PathBuf>,
    /// Output format: readable text, or the plan IR as JSON
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(args: Args) -> Exit {
    let mut session = Session::new();
    let scene = match load_scene(&mut session, args.scene.as_deref(), args.format) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let instruction = match args.instruction.as_deref() {
        Some("-") => {
            let mut s = String::new();
            if let Err(e) = std::io::stdin().read_to_string(&mut s) {
                eprintln!("error[E0001]: cannot read the instruction from standard input: {e}");
                return Exit::Usage;
            }
            s.trim_end_matches(['\n', '\r']).to_string()
        }
        Some(s) => s.to_string(),
        None => match &scene.language {
            Some(l) => l.clone(),
            None => {
                eprintln!("error[E0003]: no instruction given, and the scene has no `(:language ...)` of its own");
                eprintln!("  help: nsvlac compile \"put the mug on the plate\"");
                return Exit::Usage;
            }
        },
    };
    let out = session.compile(&instruction, &scene);
    match args.format {
        Format::Json => {
            let value = match &out.plan {
                Some(plan) => serde_json::to_value(plan).unwrap_or_default(),
                None => {
                    serde_json::json!({"plan": null, "diagnostics": render::to_json(&out.diagnostics, &session.sources)})
                }
            };
            println!(
                "{}",
                serde_json::to_string_pretty(&value).unwrap_or_default()
            );
        }
        Format::Text => {
            if let Some(plan) = &out.plan {
                print!("{}", plan_text(plan));
            }
            eprint_diagnostics(&out.diagnostics, &session.sources);
        }
    }
    exit_for(&out.diagnostics)
}

