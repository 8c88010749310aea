//! `nsvlac check`: validate hand-written or generated plans without running them.
//!
//! `--plan FILE.json` takes an external plan (a plan IR document, or the paper's strict
//! `[{"op", "args"}]` array as a VLM writes it), resolves its loose object names against the
//! scene and runs the same VAL-style symbolic execution as `compile`: schema violations,
//! unknown names and unmet preconditions come back as diagnostics with spans into the JSON.

use super::{emit_compilation, load_scene, print_failure, read_input, Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::driver::Session;

#[derive(clap::Args)]
pub struct Args {
    /// .nsv files to check (declarations, and every plan against its scene)
    pub files: Vec<std::path::PathBuf>,
    /// An external plan: an IR document or the paper's strict `[{"op","args"}]` array
    /// (`-` reads standard input)
    #[arg(long)]
    pub plan: Option<std::path::PathBuf>,
    /// Scene for --plan (default: the stdlib scene named in the plan, else stdlib's kitchen)
    #[arg(long)]
    pub scene: Option<std::path::PathBuf>,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(args: Args) -> Exit {
    match (&args.plan, args.files.is_empty()) {
        (Some(plan), true) => check_plan(plan, args.scene.as_deref(), args.format),
        (Some(_), false) => usage(
            "give either .nsv files or `--plan FILE`, not both",
            args.format,
        ),
        (None, true) => usage(
            "nothing to check: give .nsv files or `--plan FILE.json`",
            args.format,
        ),
        (None, false) => {
            if args.scene.is_some() {
                return usage(
                    "`--scene` applies to `--plan`; a .nsv file declares its own scenes",
                    args.format,
                );
            }
            super::check_nsv::run(&args.files, args.format)
        }
    }
}

fn usage(message: &str, format: Format) -> Exit {
    let d = Diagnostic::new(Code::Usage, message)
        .with_help("nsvlac check --plan plan.json --scene task.bddl, or nsvlac check plans.nsv");
    report_alone(&[d], format);
    Exit::Usage
}

/// Diagnostics that are not about any plan (usage, unreadable files).
fn report_alone(diags: &[Diagnostic], format: Format) {
    print_failure(diags, &nsvla_compiler::diag::Sources::new(), format);
}

fn check_plan(path: &std::path::Path, scene: Option<&std::path::Path>, format: Format) -> Exit {
    let mut session = Session::new();
    session.set_route(super::semantic::route_state());
    let scene = match scene {
        Some(p) => match load_scene(&mut session, Some(p), format) {
            Ok(s) => Some(s),
            Err(e) => return e,
        },
        None => None,
    };
    let text = match read_input(path) {
        Ok(t) => t,
        Err(d) => {
            // Unreadable is 2; not UTF-8 is bad input, 1.
            let exit = super::exit_for(std::slice::from_ref(&d));
            report_alone(&[d], format);
            return exit;
        }
    };
    let name = if path.as_os_str() == "-" {
        "<stdin>".to_string()
    } else {
        path.display().to_string()
    };
    let out = session.check_plan(&name, &text, scene.as_ref());
    emit_compilation(&out, &session.sources, format)
}
