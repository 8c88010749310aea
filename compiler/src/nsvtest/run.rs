//! Running a file's tests: a test's action (`compile "..."` through
//! [`Session::compile`], or `check PLAN` as `plans` does) against the test's scene (`scene
//! NAME` in it, else the last one above, else the driver's default), then every
//! expectation. `expect goal` requires each atom in the plan's goal or the scene-goal atoms
//! appended to it; `expect error CODE at "text"` requires the error's primary label to
//! cover exactly `text`. Errors that no `expect error` names fail the test
//! (`UnexpectedError`); warnings and notes never do. An instruction's labels and fixes are
//! moved into its string literal.

use super::failure::{Failure, FailureKind, TestResult};
use super::load::{anchor, has_error_in, load_file, Loaded};
use super::plans::{actual_of, check_plan, declared_lines};
use crate::diag::{has_errors, Code, Diagnostic, Severity, SourceId, Span};
use crate::driver::Session;
use crate::nsv::decl::{Expect, ExpectKind, PlanDecl, StepDecl, TestAction, TestDecl};
use crate::scene::{Atom, Scene};
use std::path::Path;

/// Run every test of the file. When the file itself has errors, every test fails with a
/// `Setup` failure (nothing is run).
pub fn run_tests(session: &mut Session, loaded: &Loaded) -> Vec<TestResult> {
    loaded
        .module
        .tests
        .iter()
        .map(|t| run_test(session, loaded, t))
        .collect()
}

fn setup_failure(t: &TestDecl, span: Span, message: String) -> TestResult {
    TestResult {
        name: t.name.clone(),
        name_span: t.name_span.clone(),
        span: t.span.clone(),
        failures: vec![Failure {
            kind: FailureKind::Setup,
            span,
            message,
            expected: Vec::new(),
            actual: Vec::new(),
        }],
        diagnostics: Vec::new(),
        steps: Vec::new(),
    }
}

/// Move the labels and fixes of an instruction's diagnostics into its string literal in
/// the `.nsv` file (exactly when the literal has no escapes, else onto the whole literal).
fn relocate_instruction(
    mut d: Diagnostic,
    instr: SourceId,
    text: &str,
    nsv: SourceId,
    lit: &Span,
) -> Diagnostic {
    let exact = lit.len() == text.len() + 2;
    let map = |s: &Span| -> Span {
        if exact {
            lit.start + 1 + s.start..lit.start + 1 + s.end
        } else {
            lit.clone()
        }
    };
    for l in d.primary.iter_mut().chain(d.secondary.iter_mut()) {
        if l.source == instr {
            l.source = nsv;
            l.span = map(&l.span);
        }
    }
    if exact {
        for f in d.fixes.iter_mut().filter(|f| f.source == instr) {
            f.source = nsv;
            f.span = map(&f.span);
        }
    } else {
        d.fixes.retain(|f| f.source != instr);
    }
    d
}

/// What a test's action produced.
struct Outcome {
    diags: Vec<Diagnostic>,
    /// Parallel to `diags`: the text each primary label covers.
    texts: Vec<Option<String>>,
    /// The steps of the plan (`op value ...`).
    steps: Vec<String>,
    goal: Vec<Atom>,
    /// A plan was produced, so its steps and goal can be compared.
    produced: bool,
}

/// `E0201 at "the bowl"`, or the code alone when the diagnostic covers no text.
fn code_at(d: &Diagnostic, text: &Option<String>) -> String {
    match text {
        Some(t) if !t.is_empty() => format!("{} at \"{t}\"", d.code),
        _ => d.code.to_string(),
    }
}

impl Outcome {
    /// The codes of the diagnostics of severity `sev`, with the text each covers.
    fn codes(&self, sev: Severity) -> Vec<String> {
        self.diags
            .iter()
            .zip(&self.texts)
            .filter(|(d, _)| d.severity == sev)
            .map(|(d, t)| code_at(d, t))
            .collect()
    }

    /// The failure of an expectation about the plan when none was produced.
    fn no_plan(&self, what: &str, e: &Expect, expected: Vec<String>) -> Failure {
        Failure {
            kind: FailureKind::Setup,
            span: e.span.clone(),
            message: format!("no plan was produced, so its {what} cannot be compared"),
            expected,
            actual: self.codes(Severity::Error),
        }
    }
}

fn run_test(session: &mut Session, loaded: &Loaded, t: &TestDecl) -> TestResult {
    if has_error_in(loaded, &t.span) {
        return setup_failure(
            t,
            t.name_span.clone(),
            "the test has errors (see above)".into(),
        );
    }
    let Some(action) = &t.action else {
        return setup_failure(t, t.name_span.clone(), "the test has no action".into());
    };
    let action_span = match action {
        TestAction::Compile { span, .. } | TestAction::Check { span, .. } => span.clone(),
    };
    let scene = match loaded.scene(session, t.scene) {
        Ok(s) => s,
        Err(e) => return setup_failure(t, action_span, e),
    };
    let out = match run_action(session, loaded, action, &scene) {
        Ok(out) => out,
        Err((span, why)) => return setup_failure(t, span, why),
    };
    let mut failures = Vec::new();
    let mut expected_errors = Vec::new();
    for e in &t.expects {
        if let ExpectKind::Error { code, .. } = &e.kind {
            expected_errors.push(*code);
        }
        failures.extend(expectation(session, loaded, e, &out));
    }
    let unexpected: Vec<String> = out
        .diags
        .iter()
        .zip(&out.texts)
        .filter(|(d, _)| d.is_error() && !expected_errors.contains(&d.code))
        .map(|(d, t)| code_at(d, t))
        .collect();
    // `expect valid` already reports errors.
    let valid_reported = failures.iter().any(|f| f.kind == FailureKind::NotValid);
    if !unexpected.is_empty() && !valid_reported {
        failures.push(Failure {
            kind: FailureKind::UnexpectedError,
            span: action_span,
            message: format!(
                "unexpected error{}: {}",
                if unexpected.len() == 1 { "" } else { "s" },
                unexpected.join(", ")
            ),
            expected: expected_errors.iter().map(Code::to_string).collect(),
            actual: unexpected,
        });
    }
    TestResult {
        name: t.name.clone(),
        name_span: t.name_span.clone(),
        span: t.span.clone(),
        failures,
        diagnostics: out.diags,
        steps: out.steps,
    }
}

/// Run the test's action in `scene`; `Err` is where and why the action cannot run (its
/// plan is missing or has errors of its own).
fn run_action(
    session: &mut Session,
    loaded: &Loaded,
    action: &TestAction,
    scene: &Scene,
) -> Result<Outcome, (Span, String)> {
    let src = loaded.source;
    match action {
        TestAction::Compile { instruction, span } => {
            let out = session.compile(instruction, scene);
            let texts = out
                .diagnostics
                .iter()
                .map(|d| {
                    d.primary.as_ref().map(|p| {
                        let t = session.sources.text(p.source);
                        t.get(p.span.clone()).unwrap_or_default().to_string()
                    })
                })
                .collect();
            let (steps, goal) = actual_of(&out);
            let produced = out.plan.is_some();
            let diags = out
                .diagnostics
                .into_iter()
                .map(|d| relocate_instruction(d, out.source, instruction, src, span))
                .map(|d| anchor(d, src, span, "compiling this"))
                .collect();
            Ok(Outcome {
                diags,
                texts,
                steps,
                goal,
                produced,
            })
        }
        TestAction::Check { plan, span } => {
            let Some(p) = loaded.module.plans.iter().find(|p| &p.name == plan) else {
                return Err((span.clone(), format!("no plan `{plan}`")));
            };
            if has_error_in(loaded, &p.span) {
                return Err((
                    span.clone(),
                    format!("plan `{plan}` has errors (see above)"),
                ));
            }
            let c = check_plan(session, loaded, &p.name, &p.steps, span, scene);
            let text = session.sources.text(src).to_string();
            let texts = c
                .diagnostics
                .iter()
                .map(|d| {
                    d.primary
                        .as_ref()
                        .and_then(|p| text.get(p.span.clone()).map(str::to_string))
                })
                .collect();
            let produced = c.ran && !has_errors(&c.diagnostics);
            Ok(Outcome {
                diags: c.diagnostics,
                texts,
                steps: c.steps,
                goal: c.goal,
                produced,
            })
        }
    }
}

/// The failure of expectation `e` against what the action produced, if it does not hold.
fn expectation(session: &Session, loaded: &Loaded, e: &Expect, out: &Outcome) -> Option<Failure> {
    match &e.kind {
        ExpectKind::Plan { name, .. } => {
            // A missing plan was reported by `lower` (E0813).
            let p = loaded.module.plans.iter().find(|p| &p.name == name)?;
            compare_plan(session, p, &p.steps, e, out)
        }
        ExpectKind::Steps(st) => {
            let p = PlanDecl {
                name: String::new(),
                steps: st.clone(),
                scene: None,
                doc: None,
                site: Default::default(),
                span: e.span.clone(),
            };
            compare_plan(session, &p, st, e, out)
        }
        ExpectKind::Ops(ops) => {
            let want: Vec<String> = ops.iter().map(|(o, _)| o.clone()).collect();
            if !out.produced {
                return Some(out.no_plan("ops", e, want));
            }
            let have: Vec<String> = out
                .steps
                .iter()
                .map(|s: &String| s.split(' ').next().unwrap_or_default().to_string())
                .collect();
            (want != have).then(|| Failure {
                kind: FailureKind::Ops,
                span: e.span.clone(),
                message: "the ops differ (- expected, + actual)".into(),
                expected: want,
                actual: have,
            })
        }
        ExpectKind::Goal(atoms) => {
            let want: Vec<String> = atoms.iter().map(|(a, _)| a.to_string()).collect();
            if !out.produced {
                return Some(out.no_plan("goal", e, want));
            }
            let missing: Vec<String> = atoms
                .iter()
                .filter(|(a, _)| !out.goal.contains(a))
                .map(|(a, _)| a.to_string())
                .collect();
            (!missing.is_empty()).then(|| Failure {
                kind: FailureKind::Goal,
                span: e.span.clone(),
                message: format!("the goal lacks {}", missing.join(", ")),
                expected: want,
                actual: out.goal.iter().map(Atom::to_string).collect(),
            })
        }
        ExpectKind::Error { code, at, .. } => {
            let found = out.diags.iter().zip(&out.texts).any(|(d, txt)| {
                d.severity == Severity::Error
                    && d.code == *code
                    && at
                        .as_ref()
                        .is_none_or(|(a, _)| txt.as_deref() == Some(a.as_str()))
            });
            if found {
                return None;
            }
            let want = match at {
                Some((a, _)) => format!("{code} at \"{a}\""),
                None => code.to_string(),
            };
            Some(Failure {
                kind: FailureKind::MissingCode,
                span: e.span.clone(),
                message: format!("no error {want} was reported"),
                expected: vec![want],
                actual: out.codes(Severity::Error),
            })
        }
        ExpectKind::Warning { code, .. } | ExpectKind::Note { code, .. } => {
            let (sev, what) = if matches!(e.kind, ExpectKind::Warning { .. }) {
                (Severity::Warning, "warning")
            } else {
                (Severity::Note, "note")
            };
            if out
                .diags
                .iter()
                .any(|d| d.severity == sev && d.code == *code)
            {
                return None;
            }
            Some(Failure {
                kind: FailureKind::MissingCode,
                span: e.span.clone(),
                message: format!("no {what} {code} was reported"),
                expected: vec![code.to_string()],
                actual: out.codes(sev),
            })
        }
        ExpectKind::Valid => has_errors(&out.diags).then(|| Failure {
            kind: FailureKind::NotValid,
            span: e.span.clone(),
            message: "errors were reported".into(),
            expected: Vec::new(),
            actual: out.codes(Severity::Error),
        }),
    }
}

/// `expect plan`: the produced steps against the declared ones.
fn compare_plan(
    session: &Session,
    p: &PlanDecl,
    steps_decl: &[StepDecl],
    e: &Expect,
    out: &Outcome,
) -> Option<Failure> {
    let want = declared_lines(session, steps_decl);
    if !out.produced {
        return Some(out.no_plan("steps", e, want));
    }
    if want == out.steps {
        return None;
    }
    let what = if p.name.is_empty() {
        "the plan differs".to_string()
    } else {
        format!("the plan differs from `{}`", p.name)
    };
    Some(Failure {
        kind: FailureKind::Plan,
        span: e.span.clone(),
        message: format!("{what} (- expected, + actual)"),
        expected: want,
        actual: out.steps.clone(),
    })
}

/// One file's report: its own problems, its plan checks and its tests.
#[derive(Clone, Debug)]
pub struct FileReport {
    pub loaded: Loaded,
    pub tests: Vec<TestResult>,
}

/// Load a file and run its tests (in a fresh session over stdlib, so that one file's
/// vocabulary does not leak into another's).
pub fn test_file(path: &Path) -> (Session, FileReport) {
    let mut session = Session::new();
    let loaded = load_file(&mut session, path);
    let tests = run_tests(&mut session, &loaded);
    (session, FileReport { loaded, tests })
}
