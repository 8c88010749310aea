//! `nsvlac eval`: success rate, PSCR and episode length of a learned policy (or of the
//! scripted expert, for reference) on a suite of LIBERO task files.

use super::{fail, print_json, Exit, Format};
use nsvla_runtime::learn::eval::{self, Agent, EvalConfig};
use nsvla_runtime::policy::checkpoint;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(clap::Args)]
pub struct Args {
    /// Directory of .bddl task files (searched recursively; the parent directory names the suite)
    #[arg(long)]
    pub suite: PathBuf,
    /// Checkpoint directory written by `nsvlac train`
    #[arg(long, required_unless_present = "expert", conflicts_with = "expert")]
    pub policy: Option<PathBuf>,
    /// Evaluate the privileged scripted expert instead (a reference, not a learned result)
    #[arg(long)]
    pub expert: bool,
    /// Episodes per task
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Base seed of the episodes' initial states
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Parallel episodes (results do not depend on it)
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Override the per-suite episode horizons (control steps)
    #[arg(long)]
    pub horizon: Option<u32>,
    /// Write a PNG plot of SR and PSCR here
    #[arg(long)]
    pub plot: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(args: Args) -> Exit {
    let agent = match &args.policy {
        Some(dir) => match checkpoint::load(dir) {
            Ok(p) => Agent::Learned(Arc::new(p)),
            Err(d) => return fail(d),
        },
        None => Agent::Expert,
    };
    let tasks = match nsvla_runtime::run::tasks::load_suite(&args.suite) {
        Ok(t) => t,
        Err(d) => return fail(d),
    };
    for t in tasks.iter().filter(|t| t.plan.is_err()) {
        eprintln!(
            "warning: `{}` does not compile; its episodes count as failures: {}",
            t.path.display(),
            t.plan.as_ref().err().cloned().unwrap_or_default()
        );
    }
    let cfg = EvalConfig {
        episodes: args.episodes.max(1),
        seed: args.seed,
        threads: args.threads.max(1),
        horizon: args.horizon,
    };
    let report = eval::evaluate(&agent, &tasks, &cfg, std::io::stderr().is_terminal());
    match args.format {
        Format::Json => print_json(&report),
        Format::Text => print!("{}", eval::table(&report)),
    }
    if let Some(p) = &args.plot {
        if let Err(d) = eval::plot(&report, p) {
            return fail(d);
        }
    }
    Exit::Ok
}
