//! `nsvlac completions SHELL` and `nsvlac man [--out DIR]`: shell completion scripts
//! (clap_complete) and man pages (clap_mangen), generated from the clap definition of the
//! command line, so they never disagree with it.

use super::{fail, write_stdout, Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct CompletionsArgs {
    /// The shell to complete for
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

#[derive(clap::Args)]
pub struct ManArgs {
    /// Write `nsvlac.1` and one `nsvlac-SUBCOMMAND.1` per sub-command to this directory
    /// instead of printing `nsvlac.1`
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub fn completions(args: CompletionsArgs, mut cmd: clap::Command) -> Exit {
    let mut out = Vec::new();
    clap_complete::generate(args.shell, &mut cmd, "nsvlac", &mut out);
    write_stdout(&out);
    Exit::Ok
}

/// The roff text of one page.
fn page(cmd: clap::Command) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    clap_mangen::Man::new(cmd).render(&mut out)?;
    Ok(out)
}

pub fn man(args: ManArgs, cmd: clap::Command) -> Exit {
    let io = |what: String, e: std::io::Error| {
        fail::<super::UsageError>(
            Diagnostic::new(Code::IoWrite, format!("{what}: {e}")),
            Format::Text,
        )
    };
    let Some(dir) = args.out else {
        return match page(cmd) {
            Ok(text) => {
                write_stdout(&text);
                Exit::Ok
            }
            Err(e) => io("cannot render the man page".into(), e),
        };
    };
    if let Err(e) = std::fs::create_dir_all(&dir) {
        return io(format!("cannot create `{}`", dir.display()), e);
    }
    let cmd = cmd.name("nsvlac");
    let mut pages = vec![("nsvlac.1".to_string(), cmd.clone())];
    for sub in cmd.get_subcommands() {
        let name = format!("nsvlac-{}", sub.get_name());
        let page = sub
            .clone()
            .display_name(name.clone())
            .bin_name(format!("nsvlac {}", sub.get_name()));
        pages.push((format!("{name}.1"), page));
    }
    for (file, c) in pages {
        let path = dir.join(&file);
        let written = page(c).and_then(|t| nsvla_support::fs::write_atomic(&path, &t));
        if let Err(e) = written {
            return io(format!("cannot write `{}`", path.display()), e);
        }
    }
    Exit::Ok
}
