//! `nsvlac check`: validate hand-written or generated plans without running them.
//!
//! `--plan FILE.json` takes an external plan (a plan IR document, or the paper's strict
//! `[{"op", "args"}]` array as a VLM writes it), resolves its loose object names against the
//! scene and runs the same VAL-style symbolic execution as `compile`: schema violations,
//! unknown names and unmet preconditions come back as diagnostics with spans into the JSON.

use super::check_nsv::Checked;
use super::{emit_compilation, fail, fail_with, load_scene, one_stdin, read_input, Compilation};
use super::{Exit, Format};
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
    /// Scene for --plan (default: the stdlib scene named in the plan, else stdlib's
    /// kitchen); `-` reads it from standard input
    #[arg(long)]
    pub scene: Option<std::path::PathBuf>,
    /// Output format: text, or one JSON document (`nsvlac.compilation/1` for `--plan`,
    /// `nsvlac.check/1` for .nsv files)
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

pub fn run(args: Args) -> Exit {
    match (&args.plan, args.files.is_empty()) {
        (Some(plan), true) => check_plan(plan, args.scene.as_deref(), args.format),
        (Some(_), false) => usage::<Compilation>(
            "give either .nsv files or `--plan FILE`, not both",
            args.format,
        ),
        (None, true) => usage::<Checked>(
            "nothing to check: give .nsv files or `--plan FILE.json`",
            args.format,
        ),
        (None, false) => {
            if args.scene.is_some() {
                return usage::<Checked>(
                    "`--scene` applies to `--plan`; a .nsv file declares its own scenes",
                    args.format,
                );
            }
            super::check_nsv::run(&args.files, args.format)
        }
    }
}

fn usage<B: super::output::Body>(message: &str, format: Format) -> Exit {
    let d = Diagnostic::new(Code::Usage, message)
        .with_help("nsvlac check --plan plan.json --scene task.bddl, or nsvlac check plans.nsv");
    fail::<B>(d, format)
}

fn check_plan(path: &std::path::Path, scene: Option<&std::path::Path>, format: Format) -> Exit {
    let mut session = Session::new();
    session.set_route(super::semantic::route_state());
    if let Err(d) = one_stdin(&[Some(path), scene]) {
        return fail::<Compilation>(d, format);
    }
    let (scene, scene_warnings) = match scene {
        Some(p) => match load_scene::<Compilation>(&mut session, Some(p), format) {
            Ok((s, w)) => (Some(s), w),
            Err(e) => return e,
        },
        None => (None, Vec::new()),
    };
    let text = match read_input(path) {
        Ok(t) => t,
        Err(d) => return fail_with::<Compilation>(&[d], &session.sources, format),
    };
    let name = if path.as_os_str() == "-" {
        "<stdin>".to_string()
    } else {
        path.display().to_string()
    };
    let mut out = session.check_plan(&name, &super::plan_input(&text), scene.as_ref());
    out.diagnostics.splice(0..0, scene_warnings);
    emit_compilation(&out, &session.sources, format)
}
