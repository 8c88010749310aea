use super::Exit;
use nsvla_compiler::diag::{codes, Code};

#[derive(clap::Args)]
pub struct Args {
    /// The code to explain, e.g. E0201
    code: Option<String>,
    /// List every code
    #[arg(long)]
    list: bool,
    /// With --list: print the table as Markdown (the content of compiler/CODES.md)
    #[arg(long, requires = "list")]
    markdown: bool,
}

pub fn run(args: Args) -> Exit {
    if args.list || args.code.is_none() {
        if args.markdown {
            print!("{}", codes::markdown_table());
        } else {
            for c in Code::ALL {
                println!("{}  {}", c.as_str(), c.summary());
            }
        }
        return Exit::Ok;
    }
    let code = args.code.unwrap_or_default();
    match Code::parse(&code) {
        Some(c) => {
            println!("{}: {}", c.as_str(), c.summary());
            Exit::Ok
        }
        None => {
            eprintln!("error[E0003]: unknown diagnostic code `{code}`");
            eprintln!("  help: `nsvlac explain --list` lists every code");
            Exit::Usage
        }
    }
}
