use super::{emit_compilation, fail_in, load_scene, read_input, Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::driver::Session;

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
    /// Compile every line of a JSON-lines file of {"instruction", "scene"} (scene optional)
    /// and print one JSON line per line, in input order: what `--format json` prints for it
    #[arg(long, value_name = "FILE.jsonl", conflicts_with_all = ["instruction", "scene"])]
    pub batch: Option<std::path::PathBuf>,
    /// With --batch: worker threads (default: every core)
    #[arg(long, requires = "batch")]
    pub jobs: Option<usize>,
}

pub fn run(args: Args) -> Exit {
    if let Some(batch) = &args.batch {
        let jobs = args.jobs.unwrap_or_else(nsvla_support::par::default_jobs);
        return super::compile_batch::run(batch, jobs);
    }
    let mut session = Session::new();
    session.set_route(super::semantic::route_state());
    let scene = match load_scene(&mut session, args.scene.as_deref(), args.format) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let instruction = match args.instruction.as_deref() {
        Some("-") => match read_input(std::path::Path::new("-")) {
            Ok(s) => s.trim_end_matches(['\n', '\r']).to_string(),
            Err(d) => return fail_in(d, &session.sources, args.format),
        },
        Some(s) => s.to_string(),
        None => match &scene.language {
            Some(l) => l.clone(),
            None => {
                let d = Diagnostic::new(
                    Code::Usage,
                    "no instruction given, and the scene has no `(:language ...)` of its own",
                )
                .with_help("nsvlac compile \"put the mug on the plate\"");
                return fail_in(d, &session.sources, args.format);
            }
        },
    };
    let out = session.compile(&instruction, &scene);
    emit_compilation(&out, &session.sources, args.format)
}
