use super::{emit_compilation, fail, load_scene, one_stdin, read_input, Compilation, Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::driver::Session;
use std::path::Path;

#[derive(clap::Args)]
pub struct Args {
    /// The instruction to compile; `-` reads it from standard input. With a BDDL scene and
    /// no instruction, the file's own `(:language ...)` is compiled.
    pub instruction: Option<String>,
    /// Scene to ground in: a LIBERO .bddl task file or a .nsv file (default: stdlib's
    /// kitchen); `-` reads it from standard input
    #[arg(long)]
    pub scene: Option<std::path::PathBuf>,
    /// Output format: readable text, or one `nsvlac.compilation/1` JSON document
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
    if let Err(d) = one_stdin(&[
        args.instruction.as_deref().map(Path::new),
        args.scene.as_deref(),
    ]) {
        return fail::<Compilation>(d, args.format);
    }
    let (scene, scene_warnings) =
        match load_scene::<Compilation>(&mut session, args.scene.as_deref(), args.format) {
            Ok(s) => s,
            Err(e) => return e,
        };
    let instruction = match args.instruction.as_deref() {
        Some("-") => match read_input(Path::new("-")) {
            Ok(s) => s.trim_end_matches(['\n', '\r']).to_string(),
            Err(d) => return fail::<Compilation>(d, args.format),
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
                return fail::<Compilation>(d, args.format);
            }
        },
    };
    let mut out = session.compile(&instruction, &scene);
    out.diagnostics.splice(0..0, scene_warnings);
    emit_compilation(&out, &session.sources, args.format)
}
