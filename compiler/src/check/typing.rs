//! The typed-argument check every plan source shares: an object argument must have one
//! of its parameter's affordance types (`E0301`). Compiled instructions, `.nsv` plans and
//! external plans (the strict `[{"op", "args"}]` list and the IR document) all reach it:
//! `.nsv` plans and external plans call it where they know the argument's span, and
//! [`check`](super::check) calls it on every step it binds, so no plan source can skip it.

use crate::diag::{Code, Diagnostic, SourceId, Span};
use crate::ground::satisfies;
use crate::vocab::{Param, Vocabulary};

/// `E0301` if `value`, whose types are `have`, does not fit the object parameter `p` of
/// `op`; `None` if it fits or `p` takes a keyword. The diagnostic points at `at` (the
/// argument, or the step when that is all the caller knows).
pub fn argument_type(
    vocab: &Vocabulary,
    op: &str,
    p: &Param,
    value: &str,
    have: &[String],
    at: Option<(SourceId, Span)>,
) -> Option<Diagnostic> {
    if p.keyword.is_some() || satisfies(have, &p.types, vocab) {
        return None;
    }
    let want = p.types.join(" or ");
    let mut d = Diagnostic::new(
        Code::TypeMismatch,
        format!(
            "`{op}` needs its {} to be {want}, but `{value}` is not",
            p.name
        ),
    );
    if let Some((source, span)) = at {
        d = d.at(source, span, format!("not {want}"));
    }
    let is = if have.is_empty() {
        "of no declared type".to_string()
    } else {
        have.join(", ")
    };
    Some(d.with_note(format!("`{value}` is {is}")))
}
