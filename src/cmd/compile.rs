use super::{Exit, Format};

#[derive(clap::Args)]
pub struct Args {
    /// The instruction to compile; `-` reads it from standard input. With a BDDL scene and
    /// no instruction, the file's own `(:language ...)` is compiled.
    pub instruction: Option<String>,
    /// Scene to ground in: a LIBERO .bddl task file or a .nsv scene (default: stdlib's kitchen)
    #[arg(long)]
    pub scene: Option<std::path::PathBuf>,
    /// Output format: readable text, or the plan IR as JSON
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(_args: Args) -> Exit {
    eprintln!("error[E0003]: `compile` is being built");
    Exit::Usage
}
