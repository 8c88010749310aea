use super::{print_json, Exit, Format};
use nsvla_compiler::devset;

#[derive(clap::Args)]
pub struct Args {
    /// Directory of task files (searched recursively for .bddl; an EXPECTED_OPS.tsv in it
    /// gives expected op sequences)
    #[arg(default_value = "tests/libero")]
    pub dir: std::path::PathBuf,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(args: Args) -> Exit {
    if !args.dir.is_dir() {
        eprintln!("error[E0001]: `{}` is not a directory", args.dir.display());
        return Exit::Usage;
    }
    let results = devset::run(&args.dir);
    let passed = results.iter().filter(|r| r.passed()).count();
    match args.format {
        Format::Json => {
            let rows: Vec<_> = results
                .iter()
                .map(|r| {
                    serde_json::json!({"task": r.task, "instruction": r.instruction, "passed": r.passed(),
                        "ops": r.ops, "expected_ops": r.expected_ops, "missing_goal": r.missing_goal, "errors": r.errors})
                })
                .collect();
            let v = serde_json::json!({"passed": passed, "total": results.len(), "tasks": rows});
            print_json(&v);
        }
        Format::Text => {
            for r in &results {
                let mark = if r.passed() { "ok  " } else { "FAIL" };
                println!("{mark} {:<100} {}", r.task, r.ops.join(" "));
                if let Some(e) = r.expected_ops.as_ref().filter(|e| **e != r.ops) {
                    println!("       expected ops: {}", e.join(" "));
                }
                for m in &r.missing_goal {
                    println!("       goal lacks {m}");
                }
                for e in &r.errors {
                    println!("       {e}");
                }
            }
            println!("development set: {passed}/{} tasks pass", results.len());
        }
    }
    if passed == results.len() {
        Exit::Ok
    } else {
        Exit::InputErrors
    }
}
