//! What a test reports: a [`Failure`] per expectation that does not hold (with the
//! expected and actual lines and a diff), collected in a [`TestResult`].

use crate::diag::{Code, Diagnostic, SourceId, Span};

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
