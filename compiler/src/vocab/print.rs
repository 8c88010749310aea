//! The one printer of vocabulary items as `.nsv` text: parameters, primitive and predicate
//! signatures, literals and their instantiations, whole primitive declarations.
//!
//! Diagnostics quote vocabulary items through these functions (the `E0403` and `E0805`
//! notes, the checker's unmet preconditions), and so should every other reader of a
//! [`Vocabulary`](super::Vocabulary) that shows one to a person (the language server's hover
//! and completion details): the same item reads the same everywhere.
//!
//! Contract: the output is `.nsv` syntax (`grammar/nsv.md`) without backticks or other
//! decoration, so a caller may quote it as it likes; `primitive` gives a declaration that
//! the `.nsv` parser reads back to the same primitive (doc comments aside).

use super::{Condition, Literal, Param, PredicateDecl, Primitive, Term};
use std::fmt::Write as _;

/// `object: Graspable`, `container: Container | Region`, `direction: keyword(left, right)`.
pub fn param(p: &Param) -> String {
    match &p.keyword {
        Some(words) => format!("{}: keyword({})", p.name, words.join(", ")),
        None => format!("{}: {}", p.name, p.types.join(" | ")),
    }
}

/// `place_on(object: Graspable, support: Surface)`.
pub fn primitive_signature(p: &Primitive) -> String {
    let params: Vec<String> = p.params.iter().map(param).collect();
    format!("{}({})", p.name, params.join(", "))
}

/// `On(Thing, Thing)`, `Rotated(Rotatable, keyword(left, right))`.
pub fn predicate_signature(p: &PredicateDecl) -> String {
    let params: Vec<String> = p
        .params
        .iter()
        .enumerate()
        .map(|(i, t)| match p.keywords.get(i).and_then(Option::as_ref) {
            Some(words) => format!("keyword({})", words.join(", ")),
            None => t.clone(),
        })
        .collect();
    format!("{}({})", p.name, params.join(", "))
}

/// A term as written: the parameter's or constant's name, `_` for the wildcard.
pub fn term(t: &Term) -> &str {
    match t {
        Term::Param(p) => p,
        Term::Const(c) => c,
        Term::Wildcard => "_",
    }
}

/// `Holding(object)`, `!On(object, _)`.
pub fn literal(l: &Literal) -> String {
    applied(l.negated, &l.pred, l.args.iter().map(term))
}

/// A literal with its terms replaced by values (`None`: a wildcard, printed `_`):
/// `!On(porcelain_mug_1, _)`, as the checker reports preconditions.
pub fn instantiated<S: AsRef<str>>(pred: &str, values: &[Option<S>], negated: bool) -> String {
    applied(
        negated,
        pred,
        values
            .iter()
            .map(|v| v.as_ref().map_or("_", |s| s.as_ref())),
    )
}

/// `pre` statement body: `Open(container) when container: Openable hint "open it first"
/// repair open(container)`.
pub fn condition(c: &Condition) -> String {
    let mut out = literal(&c.literal);
    if let Some((param, ty)) = &c.when {
        let _ = write!(out, " when {param}: {ty}");
    }
    if let Some(u) = &c.unless {
        let _ = write!(out, " unless {}", literal(u));
    }
    if let Some(h) = &c.hint {
        let _ = write!(out, " hint {h:?}");
    }
    if let Some(r) = &c.repair {
        let args: Vec<&str> = r.args.iter().map(term).collect();
        let _ = write!(out, " repair {}({})", r.op, args.join(", "));
    }
    out
}

/// A primitive as a `.nsv` declaration (doc comments left out):
/// `primitive pick(object: Graspable) {\n  pre HandEmpty()\n  eff Holding(object)\n}`.
pub fn primitive(p: &Primitive) -> String {
    let mut out = format!("primitive {}", primitive_signature(p));
    let mut body = String::new();
    for q in p.params.iter().filter(|q| !q.aliases.is_empty()) {
        let _ = writeln!(body, "  alias {} = {}", q.name, q.aliases.join(", "));
    }
    for c in &p.pre {
        let _ = writeln!(body, "  pre {}", condition(c));
    }
    for (keyword, lits) in [("eff", &p.effects), ("goal", &p.goal)] {
        if !lits.is_empty() {
            let lits: Vec<String> = lits.iter().map(literal).collect();
            let _ = writeln!(body, "  {keyword} {}", lits.join(", "));
        }
    }
    if !body.is_empty() {
        let _ = write!(out, " {{\n{body}}}");
    }
    out
}

fn applied<'a>(negated: bool, pred: &str, args: impl Iterator<Item = &'a str>) -> String {
    let args: Vec<&str> = args.collect();
    format!(
        "{}{pred}({})",
        if negated { "!" } else { "" },
        args.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nsv;

    fn primitives(text: &str) -> Vec<Primitive> {
        let (file, d) = nsv::parse(text, Default::default());
        assert!(d.is_empty(), "{d:?}");
        let (module, d) = nsv::lower(&file, Default::default());
        assert!(d.is_empty(), "{d:?}");
        module.primitives
    }

    #[test]
    fn a_primitive_prints_as_the_declaration_that_reads_back_to_it() {
        let text = concat!(
            "primitive rotate(object: Rotatable | Thing, direction: keyword(left, right)) {\n",
            "  alias object = thing\n",
            "  pre Holding(object) when object: Graspable hint \"pick it up first\" repair pick(object)\n",
            "  pre !Rotated(object, _)\n",
            "  eff Rotated(object, direction), !Upright(object)\n",
            "  goal Rotated(object, direction)\n",
            "}",
        );
        let p = &primitives(text)[0];
        assert_eq!(primitive(p), text);
        assert_eq!(
            primitive_signature(p),
            "rotate(object: Rotatable | Thing, direction: keyword(left, right))"
        );
        assert_eq!(literal(&p.pre[1].literal), "!Rotated(object, _)");
        assert_eq!(primitives(&primitive(p)), vec![p.clone()]);
    }

    #[test]
    fn an_instantiated_literal_prints_its_wildcards_as_underscores() {
        let values = [Some("mug_1".to_string()), None];
        assert_eq!(instantiated("On", &values, true), "!On(mug_1, _)");
        assert_eq!(instantiated::<&str>("HandEmpty", &[], false), "HandEmpty()");
    }

    #[test]
    fn a_predicate_signature_spells_out_its_keywords() {
        let p = PredicateDecl {
            name: "Rotated".into(),
            params: vec!["Rotatable".into(), "keyword".into()],
            keywords: vec![None, Some(vec!["left".into(), "right".into()])],
            doc: None,
            site: Default::default(),
        };
        assert_eq!(
            predicate_signature(&p),
            "Rotated(Rotatable, keyword(left, right))"
        );
    }
}
