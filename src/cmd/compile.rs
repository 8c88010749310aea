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
}

pub fn run(args: Args) -> Exit {
    let mut session = Session::new();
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
