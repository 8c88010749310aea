use super::{Exit, Format};

#[derive(clap::Args)]
pub struct Args {
    /// .nsv files to check
    pub files: Vec<std::path::PathBuf>,
    /// An external plan: an IR document or the paper's strict `[{"op","args"}]` array
    #[arg(long)]
    pub plan: Option<std::path::PathBuf>,
    /// Scene for --plan (default: the scene named in the plan, else stdlib's kitchen)
    #[arg(long)]
    pub scene: Option<std::path::PathBuf>,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(_args: Args) -> Exit {
    eprintln!("error[E0003]: `check` is being built");
    Exit::Usage
}
