use super::{emit_compilation, exit_for, load_scene, print_failure, read_input, Exit, Format};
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
}

pub fn run(args: Args) -> Exit {
    let mut session = Session::new();
    let scene = match load_scene(&mut session, args.scene.as_deref(), args.format) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let instruction = match args.instruction.as_deref() {
        Some("-") => match read_input(std::path::Path::new("-")) {
            Ok(s) => s.trim_end_matches(['\n', '\r']).to_string(),
            Err(d) => return fail(d, &session, args.format),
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
                return fail(d, &session, args.format);
            }
        },
    };
    let out = session.compile(&instruction, &scene);
    emit_compilation(&out, &session.sources, args.format)
}

/// Report a usage or input error in the output format and return its exit code.
fn fail(d: Diagnostic, session: &Session, format: Format) -> Exit {
    print_failure(std::slice::from_ref(&d), &session.sources, format);
    exit_for(&[d])
}
