//! `nsvlac check FILE.nsv ...`: the declaration checks of .nsv files.

use super::{eprint_diagnostics, exit_for, read_input, Exit, Format};
use nsvla_compiler::diag::{render, Sources};
use nsvla_compiler::{nsv, stdlib};

pub fn run(files: &[std::path::PathBuf], format: Format) -> Exit {
    let mut sources = Sources::new();
    let mut diags = Vec::new();
    for path in files {
        match read_input(path) {
            Ok(text) => {
                let id = sources.add(path.display().to_string(), text.clone());
                let (tree, d) = nsv::parse(&text, id);
                diags.extend(d);
                let (module, d) = nsv::lower(&tree, id);
                diags.extend(d);
                diags.extend(nsv::decl::check_against(&module, &stdlib::get().vocab));
            }
            Err(d) => diags.push(d),
        }
    }
    match format {
        Format::Text => eprint_diagnostics(&diags, &sources),
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&render::to_json(&diags, &sources)).unwrap_or_default()
        ),
    }
    exit_for(&diags)
}
