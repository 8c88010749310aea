//! Groups carried one at a time: "take the soup and the sauce and put them in the basket"
//! distributes into two picks and two places, but the second pick cannot run while the hand
//! holds the first thing. When a step distributed over a group uses up a resource its own
//! precondition needs (a precondition without parameters that its effects delete:
//! `HandEmpty()` for `pick`), and the next step is distributed over the same group in the
//! same order and gives that resource back, the two are interleaved: pick A, place A, pick
//! B, place B (`N0206`). Nothing here names a primitive: the vocabulary's preconditions and
//! effects decide.

use super::model::GroundStep;
use super::reporter::Reporter;
use crate::diag::Code;
use crate::vocab::{Primitive, Vocabulary};

/// The predicate of a parameterless precondition of `p` that its own effects delete.
fn consumed(p: &Primitive) -> Option<&str> {
    p.pre.iter().find_map(|c| {
        let l = &c.literal;
        let deleted = p
            .effects
            .iter()
            .any(|e| e.negated && e.pred == l.pred && e.args.is_empty());
        (!l.negated && l.args.is_empty() && c.unless.is_none() && deleted)
            .then_some(l.pred.as_str())
    })
}

/// Does `p` add the parameterless atom `pred`?
fn restores(p: &Primitive, pred: &str) -> bool {
    p.effects
        .iter()
        .any(|e| !e.negated && e.pred == pred && e.args.is_empty())
}

fn first_values(steps: &[GroundStep]) -> Vec<&str> {
    steps
        .iter()
        .map(|s| s.args.first().map(|a| a.value.as_str()).unwrap_or(""))
        .collect()
}

/// The steps of each draft (`per_draft`, in order) flattened, with each pair of drafts that
/// must carry a group one at a time interleaved.
pub(super) fn interleave(
    per_draft: Vec<Vec<GroundStep>>,
    vocab: &Vocabulary,
    rep: &mut Reporter,
) -> Vec<GroundStep> {
    let mut out = Vec::new();
    let mut it = per_draft.into_iter().peekable();
    while let Some(a) = it.next() {
        let pair = it.peek().is_some_and(|b| one_at_a_time(&a, b, vocab));
        if !pair {
            out.extend(a);
            continue;
        }
        let b = it.next().unwrap_or_default();
        let names: Vec<String> = first_values(&a).iter().map(|n| format!("`{n}`")).collect();
        let mut d = rep
            .diag(
                Code::OneAtATime,
                format!(
                    "{} are carried one at a time: `{}` then `{}` for each",
                    names.join(" and "),
                    a[0].op,
                    b[0].op
                ),
                &b[0].span,
                "done once per thing",
            )
            .with_note(format!(
                "`{}` cannot run twice in a row: it uses up what it needs",
                a[0].op
            ));
        if rep.spans {
            d = d.with_label(rep.source, a[0].span.clone(), "the group taken here");
        }
        rep.push(d);
        for (x, y) in a.into_iter().zip(b) {
            out.push(x);
            out.push(y);
        }
    }
    out
}

fn one_at_a_time(a: &[GroundStep], b: &[GroundStep], vocab: &Vocabulary) -> bool {
    if a.len() < 2 || a.len() != b.len() {
        return false;
    }
    let same_op = |s: &[GroundStep]| s.iter().all(|x| x.op == s[0].op && x.clause == s[0].clause);
    if !same_op(a) || !same_op(b) {
        return false;
    }
    let (Some(pa), Some(pb)) = (vocab.primitive(&a[0].op), vocab.primitive(&b[0].op)) else {
        return false;
    };
    let Some(pred) = consumed(pa) else {
        return false;
    };
    restores(pb, pred) && first_values(a) == first_values(b)
}
