//! Plan unit tests and plan checks of `.nsv` files (`nsvlac test`, `nsvlac check FILE.nsv`,
//! the language server).
//!
//! ```text
//! .nsv text ─ nsv::parse ─ nsv::lower ─ check_against ─ Session::extend ─ Loaded
//! Loaded ─ check_plans ─ Session::check_steps ─┐   (the driver's one checker)
//! Loaded ─ run_tests ─ Session::compile ───────┴─ expectations ─ TestResult
//! ```
//!
//! A file is loaded once into a [`Session`] ([`load_file`], [`load_text`], or [`prepare`]
//! for a module parsed elsewhere): its vocabulary declarations extend the session's
//! vocabulary and every scene it imports is read (paths relative to the file). Then:
//!
//! - [`check_plans`] checks every `plan` against its scene (the last scene declared above
//!   it, else the driver's default scene): every argument must name an entity or region of
//!   the scene (`E0812`) whose affordance types fit the parameter (`E0301`), then the
//!   driver's VAL-style checker runs (`E0401` with the failing step, the unmet atom and the
//!   primitive's hint; `E0404` when the scene has a goal the plan does not reach). A plan
//!   that a test `check`s while expecting an error is left to that test.
//! - [`run_tests`] runs each `test`: its action (`compile "..."` through
//!   [`Session::compile`], or `check PLAN` as above) against the test's scene, then every
//!   expectation; a failed expectation is a [`Failure`] with the expected and actual
//!   values. Errors of the action that no `expect error` names fail the test too.
//!
//! Invariants: never panics, reads no file but the ones the module imports; every
//! diagnostic returned has its primary label in the `.nsv` file or none (labels of an
//! instruction are moved into its string literal; a diagnostic located in another file,
//! e.g. an imported BDDL task, is re-anchored at the statement that caused it, its own
//! location kept as a secondary label).

use crate::check::{BoundStep, SceneGoal};
use crate::diag::{
    has_errors, suggest::did_you_mean, Code, Diagnostic, Label, Severity, SourceId, Span,
};
use crate::driver::{Compilation, Session};
use crate::ground;
use crate::nsv::decl::{self, ExpectKind, Module, PlanDecl, SceneRef, TestAction, TestDecl};
use crate::scene::{bddl, Atom, Scene, SceneOrigin};
use std::path::{Path, PathBuf};

/// A `.nsv` file loaded into a session, ready for [`check_plans`] and [`run_tests`].
#[derive(Clone, Debug)]
pub struct Loaded {
    /// Display name (the path as given).
    pub name: String,
    pub source: SourceId,
    pub module: Module,
    /// The directory imports are relative to (`None`: imports cannot be read).
    pub dir: Option<PathBuf>,
    /// Parallel to `module.imports`: the imported scene, `None` if it could not be loaded.
    pub imports: Vec<Option<Scene>>,
    /// Problems of the file itself: syntax, declarations, vocabulary clashes, imports.
    pub diagnostics: Vec<Diagnostic>,
}

impl Loaded {
    /// True when the file's own problems include errors (its tests are not run).
    pub fn has_errors(&self) -> bool {
        has_errors(&self.diagnostics)
    }

    /// The scene a plan or test refers to; `Err` when it is an import that failed.
    pub fn scene(&self, session: &Session, r: Option<SceneRef>) -> Result<Scene, String> {
        match r {
            None => Ok(session.default_scene()),
            Some(SceneRef::Inline(i)) => {
                let mut s = self.module.scenes.get(i).cloned().ok_or("no such scene")?;
                s.origin = Some(SceneOrigin::Nsv {
                    path: self.name.clone(),
                });
                Ok(s)
            }
            Some(SceneRef::Import(i)) => match self.imports.get(i) {
                Some(Some(s)) => Ok(s.clone()),
                _ => Err(format!(
                    "the scene `{}` could not be loaded",
                    self.module
                        .imports
                        .get(i)
                        .map(|m| m.path.as_str())
                        .unwrap_or("?")
                )),
            },
        }
    }
}

/// Read, parse and load a `.nsv` file.
pub fn load_file(session: &mut Session, path: &Path) -> Loaded {
    match std::fs::read_to_string(path) {
        Ok(text) => load_text(
            session,
            &path.display().to_string(),
            &text,
            path.parent().map(|d| {
                if d.as_os_str().is_empty() {
                    PathBuf::from(".")
                } else {
                    d.to_path_buf()
                }
            }),
        ),
        Err(e) => Loaded {
            name: path.display().to_string(),
            source: SourceId::default(),
            module: Module::default(),
            dir: None,
            imports: Vec::new(),
            diagnostics: vec![Diagnostic::new(
                Code::IoRead,
                format!("cannot read `{}`: {e}", path.display()),
            )],
        },
    }
}

/// Parse and load `.nsv` text; `dir` is what its imports are relative to.
pub fn load_text(session: &mut Session, name: &str, text: &str, dir: Option<PathBuf>) -> Loaded {
    let source = session.sources.add(name, text);
    let (tree, mut diags) = crate::nsv::parse(text, source);
    let (module, d) = crate::nsv::lower(&tree, source);
    diags.extend(d);
    diags.extend(decl::check_against(&module, &session.vocab));
    let mut loaded = prepare(session, name, module, dir);
    diags.append(&mut loaded.diagnostics);
    loaded.diagnostics = diags;
    loaded
}

/// Load a module parsed and checked elsewhere (the language server does it): extend the
/// session's vocabulary with it and read its imports. `module.source` must be a source of
/// `session.sources`. The returned diagnostics are only those of this step.
pub fn prepare(session: &mut Session, name: &str, module: Module, dir: Option<PathBuf>) -> Loaded {
    let source = module.source;
    let mut diags = session.extend(&module);
    let mut imports = Vec::new();
    for imp in &module.imports {
        let Some(dir) = &dir else {
            diags.push(
                Diagnostic::new(
                    Code::IoRead,
                    format!("cannot read `{}`: the document has no directory", imp.path),
                )
                .at(source, imp.path_span.clone(), "imported here")
                .with_help("save the file, so that the path can be resolved relative to it"),
            );
            imports.push(None);
            continue;
        };
        let path = dir.join(&imp.path);
        let (scene, d) = bddl::load(&path, &mut session.sources);
        let failed = scene.is_none() || has_errors(&d);
        diags.extend(
            d.into_iter()
                .map(|d| anchor(d, source, &imp.path_span, "imported here")),
        );
        imports.push(if failed { None } else { scene });
    }
    Loaded {
        name: name.to_string(),
        source,
        module,
        dir,
        imports,
        diagnostics: diags,
    }
}

/// Give `d` a primary label in `source` at `span` unless it already has one there; the old
/// primary label, if any, becomes a secondary one.
fn anchor(mut d: Diagnostic, source: SourceId, span: &Span, message: &str) -> Diagnostic {
    if d.primary.as_ref().is_some_and(|p| p.source == source) {
        return d;
    }
    if let Some(old) = d.primary.take() {
        d.secondary.insert(0, old);
    }
    d.primary = Some(Label {
        source,
        span: span.clone(),
        message: message.to_string(),
    });
    d
}

/// The outcome of checking one plan.
#[derive(Clone, Debug, Default)]
pub struct PlanCheck {
    /// The steps as the checker ran them (repairs inserted), one line each:
    /// `op value value ...` in parameter order. Empty if the checker did not run.
    pub steps: Vec<String>,
    /// The plan's goal, and the goal atoms the scene demanded beyond it.
    pub goal: Vec<Atom>,
    pub diagnostics: Vec<Diagnostic>,
    /// The checker ran (no argument errors).
    pub ran: bool,
}

/// Check a declared plan (or `expect plan { ... }` steps) against `scene`.
pub fn check_plan(
    session: &mut Session,
    loaded: &Loaded,
    name: &str,
    steps: &[decl::StepDecl],
    anchor_span: &Span,
    scene: &Scene,
) -> PlanCheck {
    let source = loaded.source;
    let mut diags = Vec::new();
    let mut plan_steps = Vec::new();
    let names: Vec<&str> = scene
        .entities()
        .map(|e| e.name.as_str())
        .chain(scene.regions.iter().map(|r| r.name.as_str()))
        .collect();
    for st in steps {
        let prim = session.vocab.primitive(&st.op).cloned();
        let mut args = Vec::new();
        for (i, a) in st.args.iter().enumerate() {
            let param = match (&a.param, &prim) {
                (Some((k, _)), Some(p)) => p.param(k).cloned(),
                (None, Some(p)) => p.params.get(i).cloned(),
                _ => None,
            };
            let key = match (&a.param, &param) {
                (_, Some(p)) => p.name.clone(),
                (Some((k, _)), None) => k.clone(),
                // Positional argument of an unknown primitive, or one too many: the checker
                // reports the step's arguments.
                (None, None) => format!("#{}", i + 1),
            };
            if let Some(p) = param.as_ref().filter(|p| p.keyword.is_none()) {
                if !scene.has_name(&a.value) {
                    let mut d = Diagnostic::new(
                        Code::NsvUnknownSceneName,
                        format!(
                            "`{}` is not an entity or region of scene `{}`",
                            a.value, scene.id
                        ),
                    )
                    .at(source, a.value_span.clone(), "not in the scene");
                    if let Some(s) = did_you_mean(&a.value, names.iter().copied()) {
                        d = d.with_fix(source, a.value_span.clone(), s, "did you mean");
                    }
                    diags.push(d);
                } else {
                    let have = ground::types_of(&a.value, scene, &session.vocab);
                    let fits = p.types.is_empty()
                        || have.iter().any(|h| {
                            p.types
                                .iter()
                                .any(|w| h == w || session.vocab.is_subtype(h, w))
                        });
                    if !fits {
                        let want = p.types.join(" or ");
                        diags.push(
                            Diagnostic::new(
                                Code::TypeMismatch,
                                format!(
                                    "`{}` needs its {} to be {want}, but `{}` is not",
                                    st.op, p.name, a.value
                                ),
                            )
                            .at(source, a.value_span.clone(), format!("not {want}"))
                            .with_note(format!(
                                "`{}` is {}",
                                a.value,
                                have.join(", ")
                            )),
                        );
                    }
                }
            }
            args.push((key, a.value.clone()));
        }
        plan_steps.push(BoundStep {
            op: st.op.clone(),
            args,
            span: Some(st.span.clone()),
            inserted: None,
        });
    }
    if has_errors(&diags) {
        return PlanCheck {
            diagnostics: diags,
            ..Default::default()
        };
    }
    let goal = if scene.goal.is_empty() {
        SceneGoal::Ignore
    } else {
        SceneGoal::Require
    };
    let out = session.check_steps(source, name, &plan_steps, scene, goal);
    diags.extend(
        out.diagnostics
            .iter()
            .cloned()
            .map(|d| anchor(d, source, anchor_span, "in this plan")),
    );
    let (steps, goal) = actual_of(&out);
    PlanCheck {
        steps,
        goal,
        diagnostics: diags,
        ran: out.checked.is_some(),
    }
}

/// A checked plan's steps as lines, and its goal.
fn actual_of(out: &Compilation) -> (Vec<String>, Vec<Atom>) {
    match &out.checked {
        Some(c) => (
            c.steps
                .iter()
                .map(|s| step_line(&s.op, s.args.iter().map(|(_, v)| v.as_str())))
                .collect(),
            c.goal.iter().chain(&c.goal_from_scene).cloned().collect(),
        ),
        None => (Vec::new(), Vec::new()),
    }
}

fn step_line<'a>(op: &str, values: impl Iterator<Item = &'a str>) -> String {
    let mut s = op.to_string();
    for v in values {
        s.push(' ');
        s.push_str(v);
    }
    s
}

/// Declared steps as lines in the checker's form: values in parameter order.
pub fn declared_lines(session: &Session, steps: &[decl::StepDecl]) -> Vec<String> {
    steps
        .iter()
        .map(|st| {
            let Some(prim) = session.vocab.primitive(&st.op) else {
                return step_line(&st.op, st.args.iter().map(|a| a.value.as_str()));
            };
            let mut slots: Vec<Option<&str>> = vec![None; prim.params.len()];
            let mut extra = Vec::new();
            for (i, a) in st.args.iter().enumerate() {
                let idx = match &a.param {
                    Some((k, _)) => prim
                        .param(k)
                        .and_then(|p| prim.params.iter().position(|q| q.name == p.name)),
                    None => (i < slots.len()).then_some(i),
                };
                match idx {
                    Some(j) if slots[j].is_none() => slots[j] = Some(&a.value),
                    _ => extra.push(a.value.as_str()),
                }
            }
            step_line(&st.op, slots.into_iter().flatten().chain(extra))
        })
        .collect()
}

/// The plans of the file that some test checks while expecting an error: their errors
/// are the test's business, not the file's.
fn expected_to_fail(m: &Module) -> Vec<&str> {
    m.tests
        .iter()
        .filter(|t| {
            t.expects
                .iter()
                .any(|e| matches!(e.kind, ExpectKind::Error { .. }))
        })
        .filter_map(|t| match &t.action {
            Some(TestAction::Check { plan, .. }) => Some(plan.as_str()),
            _ => None,
        })
        .collect()
}

/// Is any error of the file itself inside `span`? (Such a plan or test is not run: its
/// problem is already reported.)
fn has_error_in(loaded: &Loaded, span: &Span) -> bool {
    loaded.diagnostics.iter().any(|d| {
        d.is_error()
            && d.primary.as_ref().is_some_and(|p| {
                p.source == loaded.source && p.span.start >= span.start && p.span.end <= span.end
            })
    })
}

/// Check every plan of the file against its scene (see the module docs). Plans with
/// errors of their own, and plans a test expects to fail, are skipped.
pub fn check_plans(session: &mut Session, loaded: &Loaded) -> Vec<(String, PlanCheck)> {
    let skip = expected_to_fail(&loaded.module);
    let mut out = Vec::new();
    for plan in &loaded.module.plans {
        if skip.contains(&plan.name.as_str()) || has_error_in(loaded, &plan.span) {
            continue;
        }
        let check = match loaded.scene(session, plan.scene) {
            Ok(scene) => check_plan(
                session,
                loaded,
                &plan.name,
                &plan.steps,
                &plan.site.span,
                &scene,
            ),
            // The import's own error is in `loaded.diagnostics`.
            Err(_) => continue,
        };
        out.push((plan.name.clone(), check));
    }
    out
}

/// What a failed expectation was about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// The action could not run (its scene or plan has errors; no action).
    Setup,
    /// `expect plan`: the steps differ.
    Plan,
    /// `expect ops`: the ops differ.
    Ops,
    /// `expect goal`: atoms missing from the goal.
    Goal,
    /// `expect error|warning|note`: no such diagnostic.
    MissingCode,
    /// The action reported errors no `expect error` names.
    UnexpectedError,
    /// `expect valid`: the action reported errors.
    NotValid,
}

/// A failed expectation: what was expected and what happened.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Failure {
    pub kind: FailureKind,
    /// In the `.nsv` file: the expectation, or the action.
    pub span: Span,
    pub message: String,
    /// Expected lines (steps, ops, atoms, codes).
    pub expected: Vec<String>,
    /// Actual lines.
    pub actual: Vec<String>,
}

impl Failure {
    /// The difference as text: a line diff (`-` expected, `+` actual) for plans and ops,
    /// the two lists otherwise; empty when there is nothing to compare.
    pub fn diff(&self) -> String {
        if self.expected.is_empty() && self.actual.is_empty() {
            return String::new();
        }
        match self.kind {
            FailureKind::Plan | FailureKind::Ops => {
                let e = self.expected.join("\n") + "\n";
                let a = self.actual.join("\n") + "\n";
                let diff = similar::TextDiff::from_lines(&e, &a);
                let mut s = String::new();
                for c in diff.iter_all_changes() {
                    let sign = match c.tag() {
                        similar::ChangeTag::Delete => "-",
                        similar::ChangeTag::Insert => "+",
                        similar::ChangeTag::Equal => " ",
                    };
                    s.push_str(&format!("{sign} {}", c.value()));
                    if c.missing_newline() {
                        s.push('\n');
                    }
                }
                s
            }
            _ => {
                let list = |v: &[String]| {
                    if v.is_empty() {
                        "(none)".to_string()
                    } else {
                        v.join(", ")
                    }
                };
                format!(
                    "expected: {}\n  actual: {}\n",
                    list(&self.expected),
                    list(&self.actual)
                )
            }
        }
    }

    /// The failure as an `E0821` diagnostic in `source`.
    pub fn to_diagnostic(&self, source: SourceId, test: &str) -> Diagnostic {
        let mut d = Diagnostic::new(
            Code::NsvTestFailed,
            format!("test \"{test}\" failed: {}", self.message),
        )
        .at(source, self.span.clone(), "this expectation does not hold");
        for line in self.diff().lines() {
            d = d.with_note(line.to_string());
        }
        d
    }
}

/// The result of one test.
#[derive(Clone, Debug)]
pub struct TestResult {
    pub name: String,
    /// The name's string literal in the `.nsv` file.
    pub name_span: Span,
    /// The whole test statement.
    pub span: Span,
    /// Empty when the test passed.
    pub failures: Vec<Failure>,
    /// What the action reported (located in the `.nsv` file).
    pub diagnostics: Vec<Diagnostic>,
    /// The steps the action produced (`op value ...`), if it produced a plan.
    pub steps: Vec<String>,
}

impl TestResult {
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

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

fn run_test(session: &mut Session, loaded: &Loaded, t: &TestDecl) -> TestResult {
    let src = loaded.source;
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
    // Run the action: diagnostics (with the text each primary label covers), steps, goal.
    let (diags, texts, steps, goal, produced): (Vec<Diagnostic>, Vec<Option<String>>, _, _, bool) =
        match action {
            TestAction::Compile { instruction, span } => {
                let out = session.compile(instruction, &scene);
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
                (diags, texts, steps, goal, produced)
            }
            TestAction::Check { plan, span } => {
                let Some(p) = loaded.module.plans.iter().find(|p| &p.name == plan) else {
                    return setup_failure(t, span.clone(), format!("no plan `{plan}`"));
                };
                if has_error_in(loaded, &p.span) {
                    return setup_failure(
                        t,
                        span.clone(),
                        format!("plan `{plan}` has errors (see above)"),
                    );
                }
                let c = check_plan(session, loaded, &p.name, &p.steps, span, &scene);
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
                (c.diagnostics, texts, c.steps, c.goal, produced)
            }
        };
    let mut failures = Vec::new();
    let codes_of = |sev: Severity| -> Vec<String> {
        diags
            .iter()
            .zip(&texts)
            .filter(|(d, _)| d.severity == sev)
            .map(|(d, t)| match t {
                Some(t) if !t.is_empty() => format!("{} at \"{t}\"", d.code),
                _ => d.code.to_string(),
            })
            .collect()
    };
    let no_plan = |what: &str, e: &decl::Expect, expected: Vec<String>| Failure {
        kind: FailureKind::Setup,
        span: e.span.clone(),
        message: format!("no plan was produced, so its {what} cannot be compared"),
        expected,
        actual: codes_of(Severity::Error),
    };
    let mut expected_errors = Vec::new();
    for e in &t.expects {
        match &e.kind {
            ExpectKind::Plan { name, .. } => {
                let Some(p) = loaded.module.plans.iter().find(|p| &p.name == name) else {
                    continue; // E0813 was reported by `lower`
                };
                compare_plan(
                    session,
                    p,
                    &p.steps,
                    e,
                    produced,
                    &steps,
                    &mut failures,
                    &no_plan,
                );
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
                compare_plan(
                    session,
                    &p,
                    st,
                    e,
                    produced,
                    &steps,
                    &mut failures,
                    &no_plan,
                );
            }
            ExpectKind::Ops(ops) => {
                let want: Vec<String> = ops.iter().map(|(o, _)| o.clone()).collect();
                if !produced {
                    failures.push(no_plan("ops", e, want));
                    continue;
                }
                let have: Vec<String> = steps
                    .iter()
                    .map(|s: &String| s.split(' ').next().unwrap_or_default().to_string())
                    .collect();
                if want != have {
                    failures.push(Failure {
                        kind: FailureKind::Ops,
                        span: e.span.clone(),
                        message: "the ops differ (- expected, + actual)".into(),
                        expected: want,
                        actual: have,
                    });
                }
            }
            ExpectKind::Goal(atoms) => {
                let want: Vec<String> = atoms.iter().map(|(a, _)| a.to_string()).collect();
                if !produced {
                    failures.push(no_plan("goal", e, want));
                    continue;
                }
                let missing: Vec<String> = atoms
                    .iter()
                    .filter(|(a, _)| !goal.contains(a))
                    .map(|(a, _)| a.to_string())
                    .collect();
                if !missing.is_empty() {
                    failures.push(Failure {
                        kind: FailureKind::Goal,
                        span: e.span.clone(),
                        message: format!("the goal lacks {}", missing.join(", ")),
                        expected: want,
                        actual: goal.iter().map(Atom::to_string).collect(),
                    });
                }
            }
            ExpectKind::Error { code, at, .. } => {
                expected_errors.push(*code);
                let found = diags.iter().zip(&texts).any(|(d, txt)| {
                    d.severity == Severity::Error
                        && d.code == *code
                        && at
                            .as_ref()
                            .is_none_or(|(a, _)| txt.as_deref() == Some(a.as_str()))
                });
                if !found {
                    let want = match at {
                        Some((a, _)) => format!("{code} at \"{a}\""),
                        None => code.to_string(),
                    };
                    failures.push(Failure {
                        kind: FailureKind::MissingCode,
                        span: e.span.clone(),
                        message: format!("no error {want} was reported"),
                        expected: vec![want],
                        actual: codes_of(Severity::Error),
                    });
                }
            }
            ExpectKind::Warning { code, .. } | ExpectKind::Note { code, .. } => {
                let sev = if matches!(e.kind, ExpectKind::Warning { .. }) {
                    Severity::Warning
                } else {
                    Severity::Note
                };
                if !diags.iter().any(|d| d.severity == sev && d.code == *code) {
                    let what = if sev == Severity::Warning {
                        "warning"
                    } else {
                        "note"
                    };
                    failures.push(Failure {
                        kind: FailureKind::MissingCode,
                        span: e.span.clone(),
                        message: format!("no {what} {code} was reported"),
                        expected: vec![code.to_string()],
                        actual: codes_of(sev),
                    });
                }
            }
            ExpectKind::Valid => {
                if has_errors(&diags) {
                    failures.push(Failure {
                        kind: FailureKind::NotValid,
                        span: e.span.clone(),
                        message: "errors were reported".into(),
                        expected: Vec::new(),
                        actual: codes_of(Severity::Error),
                    });
                }
            }
        }
    }
    let unexpected: Vec<String> = diags
        .iter()
        .zip(&texts)
        .filter(|(d, _)| d.is_error() && !expected_errors.contains(&d.code))
        .map(|(d, t)| match t {
            Some(t) if !t.is_empty() => format!("{} at \"{t}\"", d.code),
            _ => d.code.to_string(),
        })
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
        diagnostics: diags,
        steps,
    }
}

#[allow(clippy::too_many_arguments)]
fn compare_plan(
    session: &Session,
    p: &PlanDecl,
    steps_decl: &[decl::StepDecl],
    e: &decl::Expect,
    produced: bool,
    actual: &[String],
    failures: &mut Vec<Failure>,
    no_plan: &dyn Fn(&str, &decl::Expect, Vec<String>) -> Failure,
) {
    let want = declared_lines(session, steps_decl);
    if !produced {
        failures.push(no_plan("steps", e, want));
        return;
    }
    if want != actual {
        let what = if p.name.is_empty() {
            "the plan differs".to_string()
        } else {
            format!("the plan differs from `{}`", p.name)
        };
        failures.push(Failure {
            kind: FailureKind::Plan,
            span: e.span.clone(),
            message: format!("{what} (- expected, + actual)"),
            expected: want,
            actual: actual.to_vec(),
        });
    }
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
