//! Lowering `plan NAME { steps }` and `test "name" { action; expect ...; scene NAME }`.
//! A plan or test belongs to the last scene declared above it (a test may name another
//! with `scene NAME`). Plans named by tests may be declared after them: their names are
//! collected as pending and checked at the end of [`lower`](super::lower).

use super::cursor::TermCursor;
use super::lowering::{site, with_suggestion, Lowering};
use super::model::{
    Expect, ExpectKind, PlanArg, PlanDecl, SceneRef, StepDecl, TestAction, TestDecl, UseKind,
    EXPECT_KINDS, TEST_KEYWORDS,
};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Diagnostic, Span};
use crate::nsv::syntax::{span_of, split_commas, Punct, Statement, Term};

impl Lowering {
    pub(super) fn plan(&mut self, s: &Statement) {
        let mut cur = TermCursor::new(s);
        let Some((name, span)) = self.expect_ident(&mut cur, "the plan's name") else {
            return;
        };
        self.expect_end(&cur, "the plan's name");
        if s.block.is_none() {
            self.err(
                Code::NsvMalformed,
                format!("plan `{name}` has no steps"),
                span.clone(),
                "expected `{` after the name",
            );
        }
        let steps = self.steps(s.children());
        if let Some(prev) = self.m.plans.iter().find(|p| p.name == name) {
            let first = prev.site.span.clone();
            self.duplicate("plan", name, &span, &first);
            return;
        }
        self.m.plans.push(PlanDecl {
            name: name.to_string(),
            steps,
            scene: self.current_scene,
            doc: s.doc(),
            site: site(self.source, &span),
            span: s.span.clone(),
        });
    }

    pub(super) fn steps(&mut self, stmts: &[Statement]) -> Vec<StepDecl> {
        let mut out = Vec::new();
        for c in stmts {
            self.no_block(c);
            self.use_(UseKind::Primitive, &c.head.name, &c.head.span);
            let mut args = Vec::new();
            let mut cur = TermCursor::new(c);
            let mut named_seen = false;
            while let Some(t) = cur.peek() {
                if t.is_punct(Punct::Comma) && !args.is_empty() {
                    cur.next();
                    continue;
                }
                let Some((v, vsp)) = self.expect_ident(&mut cur, "an argument") else {
                    break;
                };
                if cur.eat(Punct::Colon) {
                    let Some((val, valsp)) = self.expect_ident(&mut cur, "the argument's value")
                    else {
                        break;
                    };
                    named_seen = true;
                    args.push(PlanArg {
                        param: Some((v.to_string(), vsp)),
                        value: val.to_string(),
                        value_span: valsp,
                    });
                } else {
                    if named_seen {
                        let d = Diagnostic::new(
                            Code::NsvMalformed,
                            "a positional argument after a named one",
                        )
                        .at(self.source, vsp.clone(), "positional")
                        .with_help("write every argument as `param: value` once one is named");
                        self.push(d);
                    }
                    args.push(PlanArg {
                        param: None,
                        value: v.to_string(),
                        value_span: vsp,
                    });
                }
            }
            out.push(StepDecl {
                op: c.head.name.clone(),
                op_span: c.head.span.clone(),
                args,
                span: c.span.clone(),
            });
        }
        out
    }
    pub(super) fn test(&mut self, s: &Statement, pending_plans: &mut Vec<(String, Span)>) {
        let mut cur = TermCursor::new(s);
        let Some(t) = cur.peek().filter(|t| t.string().is_some()) else {
            self.expected(&cur, "the test's name in quotes");
            return;
        };
        cur.next();
        self.expect_end(&cur, "the test's name");
        let name = t.string().expect("checked").to_string();
        let name_span = t.span.clone();
        if s.block.is_none() {
            self.err(
                Code::NsvMalformed,
                "a test has a body",
                name_span.clone(),
                "expected `{` after the name",
            );
            return;
        }
        let mut test = TestDecl {
            name: name.clone(),
            name_span: name_span.clone(),
            action: None,
            expects: Vec::new(),
            scene: self.current_scene,
            doc: s.doc(),
            span: s.span.clone(),
        };
        let mut action_span: Option<Span> = None;
        for c in s.children() {
            match c.head.name.as_str() {
                "compile" | "check" => {
                    let action = self.test_action(c, pending_plans);
                    if let Some(first) = &action_span {
                        let d = Diagnostic::new(Code::NsvTestAction, "a test has one action")
                            .at(self.source, c.head.span.clone(), "second action")
                            .with_label(self.source, first.clone(), "first action")
                            .with_help("split it into two tests");
                        self.push(d);
                        continue;
                    }
                    action_span = Some(c.head.span.clone());
                    test.action = action;
                }
                "expect" => {
                    if let Some(e) = self.expect(c, pending_plans) {
                        test.expects.push(e);
                    }
                }
                "scene" => {
                    if let Some(r) = self.test_scene(c) {
                        test.scene = Some(r);
                    }
                }
                _ => self.unknown_keyword(c, TEST_KEYWORDS, "in a test"),
            }
        }
        if action_span.is_none() {
            let d = Diagnostic::new(
                Code::NsvTestAction,
                format!("test \"{name}\" has no action"),
            )
            .at(self.source, name_span.clone(), "this test does nothing")
            .with_help("add `compile \"instruction\"` or `check PLAN`");
            self.push(d);
        }
        if let Some(prev) = self.m.tests.iter().find(|t| t.name == name) {
            let first = prev.name_span.clone();
            self.duplicate("test", &name, &name_span, &first);
            return;
        }
        self.m.tests.push(test);
    }

    /// `compile "instruction"` or `check PLAN` (the plan may be declared further down).
    fn test_action(
        &mut self,
        c: &Statement,
        pending_plans: &mut Vec<(String, Span)>,
    ) -> Option<TestAction> {
        self.no_block(c);
        let mut cur = TermCursor::new(c);
        let action = if c.head.name == "compile" {
            match cur.peek().filter(|t| t.string().is_some()) {
                Some(t) => {
                    cur.next();
                    Some(TestAction::Compile {
                        instruction: t.string().expect("checked").into(),
                        span: t.span.clone(),
                    })
                }
                None => {
                    self.expected(&cur, "the instruction in quotes");
                    None
                }
            }
        } else {
            self.expect_ident(&mut cur, "the name of a plan")
                .map(|(p, sp)| {
                    pending_plans.push((p.to_string(), sp.clone()));
                    self.use_(UseKind::Plan, p, &sp);
                    TestAction::Check {
                        plan: p.to_string(),
                        span: sp,
                    }
                })
        };
        self.expect_end(&cur, "the test's action");
        action
    }

    /// `scene NAME` in a test: a scene declared above it.
    fn test_scene(&mut self, c: &Statement) -> Option<SceneRef> {
        let mut found = None;
        self.no_block(c);
        let mut cur = TermCursor::new(c);
        if let Some((sn, ssp)) = self.expect_ident(&mut cur, "the name of a scene declared above") {
            match self.find_scene(sn) {
                Some(r) => {
                    self.use_(UseKind::Scene, sn, &ssp);
                    found = Some(r);
                }
                None => {
                    let ids = self.scene_ids();
                    let sugg = did_you_mean(sn, ids.iter().map(String::as_str));
                    let d = Diagnostic::new(
                        Code::NsvUnknownScene,
                        format!("no scene `{sn}` is declared above"),
                    )
                    .at(self.source, ssp.clone(), "unknown scene");
                    let d = with_suggestion(d, self.source, ssp, sugg);
                    self.push(d);
                }
            }
        }
        self.expect_end(&cur, "the scene's name");
        found
    }

    pub(super) fn find_scene(&self, id: &str) -> Option<SceneRef> {
        if let Some(i) = self.m.scenes.iter().position(|s| s.id == id) {
            return Some(SceneRef::Inline(i));
        }
        self.m
            .imports
            .iter()
            .position(|i| i.id() == id)
            .map(SceneRef::Import)
    }

    pub(super) fn expect(
        &mut self,
        c: &Statement,
        pending_plans: &mut Vec<(String, Span)>,
    ) -> Option<Expect> {
        let mut cur = TermCursor::new(c);
        let Some((kind, kspan)) = cur
            .peek()
            .and_then(|t| t.ident().map(|k| (k, t.span.clone())))
        else {
            self.expected(
                &cur,
                "what to expect (`plan`, `ops`, `goal`, `error`, `warning`, `note` or `valid`)",
            );
            return None;
        };
        cur.next();
        if kind != "plan" {
            self.no_block(c);
        }
        let span = c.span.clone();
        let kind = match kind {
            "plan" => {
                if c.block.is_some() {
                    self.expect_end(&cur, "`expect plan`");
                    ExpectKind::Steps(self.steps(c.children()))
                } else {
                    let (n, nsp) =
                        self.expect_ident(&mut cur, "the name of a plan, or `{ steps }`")?;
                    self.expect_end(&cur, "the plan's name");
                    pending_plans.push((n.to_string(), nsp.clone()));
                    self.use_(UseKind::Plan, n, &nsp);
                    ExpectKind::Plan {
                        name: n.to_string(),
                        name_span: nsp,
                    }
                }
            }
            "ops" => {
                let ops = self.name_list(&mut cur, "a primitive");
                for (o, sp) in &ops {
                    self.use_(UseKind::Primitive, o, sp);
                }
                ExpectKind::Ops(ops)
            }
            "goal" => {
                let mut atoms = Vec::new();
                let items: Vec<&[Term]> = split_commas(cur.rest());
                if items.is_empty() {
                    self.expected(&cur, "an atom such as `On(a, b)`");
                }
                for item in items {
                    let anchor = span_of(item).unwrap_or(kspan.clone());
                    let mut ic = TermCursor::over(item, anchor);
                    if let Some((a, _, sp)) = self.atom(&mut ic) {
                        atoms.push((a, sp));
                    }
                    self.expect_end(&ic, "the atom");
                }
                ExpectKind::Goal(atoms)
            }
            "error" | "warning" | "note" => {
                let (code, code_span) = self.code(&mut cur)?;
                let k = kind;
                let mut at = None;
                if k == "error" && cur.eat_word("at").is_some() {
                    match cur.peek().filter(|t| t.string().is_some()) {
                        Some(t) => {
                            at = Some((t.string().expect("checked").to_string(), t.span.clone()));
                            cur.next();
                        }
                        None => self.expected(&cur, "the text the error points at, in quotes"),
                    }
                }
                self.expect_end(&cur, "the expectation");
                match k {
                    "error" => ExpectKind::Error {
                        code,
                        code_span,
                        at,
                    },
                    "warning" => ExpectKind::Warning { code, code_span },
                    _ => ExpectKind::Note { code, code_span },
                }
            }
            "valid" => {
                self.expect_end(&cur, "`expect valid`");
                ExpectKind::Valid
            }
            other => {
                let sugg = did_you_mean(other, EXPECT_KINDS.iter().copied());
                let d =
                    Diagnostic::new(Code::NsvMalformed, format!("unknown expectation `{other}`"))
                        .at(self.source, kspan.clone(), "not an expectation")
                        .with_note(format!("expected one of: {}", EXPECT_KINDS.join(", ")));
                let d = with_suggestion(d, self.source, kspan, sugg);
                self.push(d);
                return None;
            }
        };
        Some(Expect { kind, span })
    }

    /// A diagnostic code such as `E0201` (an identifier token).
    pub(super) fn code(&mut self, cur: &mut TermCursor) -> Option<(Code, Span)> {
        let (text, sp) = self.expect_ident(cur, "a diagnostic code such as `E0401`")?;
        match Code::parse(text) {
            Some(c) => Some((c, sp)),
            None => {
                let sugg = did_you_mean(text, Code::ALL.iter().map(|c| c.as_str()));
                let d = Diagnostic::new(
                    Code::NsvUnknownCode,
                    format!("`{text}` is not a diagnostic code"),
                )
                .at(self.source, sp.clone(), "unknown code")
                .with_note("`nsvlac explain --list` lists every code");
                let d = with_suggestion(d, self.source, sp, sugg);
                self.push(d);
                None
            }
        }
    }
}
