//! The one place where a document's diagnostics beyond syntax and lowering are computed:
//! declarations checked against stdlib, the document's vocabulary and imports, plan checks
//! and test runs through `nsvla_compiler::nsvtest`. `nsvlac check FILE.nsv` and
//! `nsvlac test` run the same phases; the editor sees what they report, less the notes
//! that are about a scene rather than the document.

use nsvla_compiler::diag::{Code, Diagnostic, Severity, Sources};
use nsvla_compiler::driver::Session;
use nsvla_compiler::nsv::decl::{self, Module};
use nsvla_compiler::nsvtest;
use std::path::Path;

/// The checks run on a lowered document, after its syntax and lowering diagnostics
/// (`earlier`): declarations (`E08xx`) and every reference checked against stdlib; the
/// document's vocabulary added to stdlib's (`E0802` for clashes); its imports read
/// (relative to `dir`); every plan checked against its scene (VAL errors such as `E0401`
/// on the failing step); every test run, a failed expectation reported as `E0821` on it
/// together with the action's unexpected errors. Notes of plan checks and of the actions
/// are left out. Labels into sources that `sources` does not hold (an imported BDDL) are
/// dropped.
pub(crate) fn checks(
    module: &Module,
    sources: &Sources,
    earlier: &[Diagnostic],
    dir: Option<&Path>,
) -> Vec<Diagnostic> {
    let mut out = decl::check_against(module, &crate::analysis::std().vocab);
    let mut session = Session::new();
    session.sources = sources.clone();
    let mut loaded = nsvtest::prepare(
        &mut session,
        "<document>",
        module.clone(),
        dir.map(Path::to_path_buf),
    );
    out.append(&mut loaded.diagnostics);
    loaded.diagnostics = earlier.iter().chain(&out).cloned().collect();
    for (_, c) in nsvtest::check_plans(&mut session, &loaded) {
        out.extend(
            c.diagnostics
                .into_iter()
                .filter(|d| d.severity != Severity::Note),
        );
    }
    for (t, r) in module
        .tests
        .iter()
        .zip(nsvtest::run_tests(&mut session, &loaded))
    {
        if r.passed() {
            continue;
        }
        let expected: Vec<Code> = t
            .expects
            .iter()
            .filter_map(|e| match &e.kind {
                decl::ExpectKind::Error { code, .. } => Some(*code),
                _ => None,
            })
            .collect();
        for f in &r.failures {
            out.push(f.to_diagnostic(module.source, &r.name));
        }
        out.extend(
            r.diagnostics
                .into_iter()
                .filter(|d| d.is_error() && !expected.contains(&d.code)),
        );
    }
    // Only labels this document's table knows (the server resolves them).
    let known = sources.len() as u32;
    for d in &mut out {
        d.secondary.retain(|l| l.source.0 < known);
        d.fixes.retain(|f| f.source.0 < known);
    }
    out
}
