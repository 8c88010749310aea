//! `nsvlac`: the nsvla command-line tool.
//!
//! Exit codes (stable): 0 success; 1 the input has errors (diagnostics were printed);
//! 2 usage or I/O error; 101 internal error (a bug: please report it).

mod cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// mimalloc instead of the system allocator: the compiler's phases allocate many small,
/// short-lived strings and vectors (`cargo bench -p nsvla-compiler --bench compile`
/// measures it the same way).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(
    name = "nsvlac",
    version,
    about = "Compile robot-manipulation instructions into verified plans and run them on a simulated arm"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compile an instruction into a plan IR document
    Compile(cmd::compile::Args),
    /// Check .nsv files, or an external plan (`--plan FILE.json`), against their scenes
    Check(cmd::check::Args),
    /// Explain a diagnostic code, or list all codes
    Explain(cmd::explain::Args),
    /// Compile every task file of a directory from its own instruction and print the score
    Devset(cmd::devset::Args),
    /// Format .nsv files in place (`--check`: only report the files that would change)
    Fmt(cmd::fmt::Args),
    /// Run the plan unit tests of .nsv files (default: examples/)
    Test(cmd::test::Args),
    /// Train the learned policy (pointer classifier + chunked solver) from demonstrations
    Train(cmd::train::Args),
    /// Fine-tune a trained policy by hierarchical RL (H-GRPO + AWR, KL-anchored)
    Finetune(cmd::finetune::Args),
    /// Evaluate a policy (or the scripted expert) on a suite of task files: SR, PSCR, length
    Eval(cmd::eval::Args),
    /// Execute an instruction or a plan with the scripted expert in the simulator
    Run(cmd::run::Args),
    /// Record demonstrations of the scripted expert on a directory of task files
    Demos(cmd::demos::Args),
    /// Measure timings (`bench policy`: decision latency; `bench sim`: simulator throughput;
    /// `bench expert`: the scripted expert's success table)
    Bench(cmd::bench::Args),
    /// Run the language server for .nsv files (LSP over standard input and output)
    Lsp(cmd::lsp::Args),
}

fn main() -> ExitCode {
    // candle's CPU kernels stay single-threaded (on 2 cores, threads made small ops ~100x
    // slower); the learned policy parallelises across environments instead. Set before any
    // thread exists, and only where the user has not chosen.
    for var in ["RAYON_NUM_THREADS", "CANDLE_NUM_THREADS"] {
        if std::env::var_os(var).is_none() {
            std::env::set_var(var, "1");
        }
    }
    // A panic is a bug in nsvla: report it as an internal error with exit code 101.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("error[E0099]: internal error: {info}");
        eprintln!("  note: this is a bug in nsvlac; please report it with the command line that caused it");
    }));
    let cli = Cli::parse();
    let result = std::panic::catch_unwind(|| match cli.command {
        Command::Compile(a) => cmd::compile::run(a),
        Command::Check(a) => cmd::check::run(a),
        Command::Explain(a) => cmd::explain::run(a),
        Command::Devset(a) => cmd::devset::run(a),
        Command::Fmt(a) => cmd::fmt::run(a),
        Command::Train(a) => cmd::train::run(a),
        Command::Finetune(a) => cmd::finetune::run(a),
        Command::Eval(a) => cmd::eval::run(a),
        Command::Run(a) => cmd::run::run(a),
        Command::Demos(a) => cmd::demos::run(a),
        Command::Bench(a) => cmd::bench::run(a),
        Command::Lsp(a) => cmd::lsp::run(a),
        Command::Test(a) => cmd::test::run(a),
    });
    match result {
        Ok(code) => code.into(),
        Err(_) => ExitCode::from(101),
    }
}
