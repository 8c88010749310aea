//! `:fixtures`/`:objects` (`a b - category` runs, duplicates `E0608`) and the atoms of
//! `:init` and `:goal` (`(And ...)` or one atom): predicates matched case-insensitively
//! and stored in BDDL spelling with their arity; an init atom naming something undeclared
//! is dropped with `W0602` (as LIBERO's loader does), in the goal it is `E0605`.

use super::importer::{DiagMut, Importer, INIT_PREDICATES, PREDICATES};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Diagnostic, Span};
use crate::scene::model::{Atom, Entity, EntityKind};
use crate::scene::sexpr::SExpr;
use std::collections::BTreeMap;

impl Importer<'_> {
    pub(super) fn entities(&mut self, body: &[SExpr], kind: EntityKind, sec_span: Span) {
        let mut pending: Vec<(String, Span)> = Vec::new();
        let mut i = 0;
        while i < body.len() {
            let e = &body[i];
            let Some(a) = e.atom() else {
                self.err(
                    Code::BddlMalformed,
                    e.span(),
                    "expected names followed by `- category`",
                    "unexpected list",
                );
                i += 1;
                continue;
            };
            if a == "-" {
                match body.get(i + 1).and_then(SExpr::atom) {
                    Some(cat) if cat != "-" => {
                        if pending.is_empty() {
                            self.err(
                                Code::BddlMalformed,
                                e.span(),
                                format!("`- {cat}` has no names before it"),
                                "nothing declared here",
                            );
                        }
                        for (name, span) in pending.drain(..) {
                            let ent = Entity {
                                name,
                                category: cat.to_string(),
                                kind,
                                span: Some(span),
                            };
                            match kind {
                                EntityKind::Fixture => self.scene.fixtures.push(ent),
                                EntityKind::Object => self.scene.objects.push(ent),
                            }
                        }
                        i += 2;
                    }
                    _ => {
                        self.err(
                            Code::BddlMalformed,
                            e.span(),
                            "`-` must be followed by a category",
                            "no category after this",
                        );
                        pending.clear();
                        i += 1;
                    }
                }
                continue;
            }
            pending.push((a.to_string(), e.span()));
            i += 1;
        }
        if let Some((first, span)) = pending.first() {
            let span = span.start..pending.last().expect("non-empty").1.end;
            let _ = sec_span;
            self.err(
                Code::BddlMalformed,
                span,
                format!("`{first}` has no category"),
                "expected `- category` after these names",
            )
            .set_help(format!(
                "write `{} - CATEGORY`",
                pending
                    .iter()
                    .map(|p| p.0.as_str())
                    .collect::<Vec<_>>()
                    .join(" ")
            ));
        }
    }

    pub(super) fn check_entities(&mut self) {
        let mut seen: BTreeMap<String, Option<Span>> = BTreeMap::new();
        let mut keep_f = Vec::new();
        let mut keep_o = Vec::new();
        let all: Vec<Entity> = self
            .scene
            .fixtures
            .drain(..)
            .chain(self.scene.objects.drain(..))
            .collect();
        for e in all {
            if let Some(prev) = seen.get(&e.name) {
                let mut d = Diagnostic::new(
                    Code::BddlDuplicate,
                    format!("`{}` is declared twice", e.name),
                )
                .at(
                    self.source,
                    e.span.clone().unwrap_or(0..0),
                    "declared again here",
                )
                .with_note("the first declaration is kept");
                if let Some(p) = prev {
                    d = d.with_label(self.source, p.clone(), "first declared here");
                }
                self.diags.push(d);
                continue;
            }
            seen.insert(e.name.clone(), e.span.clone());
            match e.kind {
                EntityKind::Fixture => keep_f.push(e),
                EntityKind::Object => keep_o.push(e),
            }
        }
        self.scene.fixtures = keep_f;
        self.scene.objects = keep_o;
    }

    /// `(Pred arg ...)` of `:init`: LIBERO's predicates and [`INIT_PREDICATES`].
    pub(super) fn init_atom(&mut self, e: &SExpr) -> Option<(Atom, Span, Vec<Span>)> {
        self.atom_of(e, &INIT_PREDICATES)
    }

    /// `(Pred arg ...)`: checks shape, predicate and arity (names are checked later).
    pub(super) fn atom(&mut self, e: &SExpr) -> Option<(Atom, Span, Vec<Span>)> {
        self.atom_of(e, &[])
    }

    fn atom_of(
        &mut self,
        e: &SExpr,
        extra: &[(&'static str, usize)],
    ) -> Option<(Atom, Span, Vec<Span>)> {
        let Some(items) = e.list() else {
            self.err(
                Code::BddlMalformed,
                e.span(),
                "expected an atom `(Predicate arg ...)`",
                "not an atom",
            );
            return None;
        };
        let Some(pred) = items.first().and_then(SExpr::atom) else {
            self.err(
                Code::BddlMalformed,
                e.span(),
                "an atom starts with a predicate name",
                "expected `(Predicate arg ...)`",
            );
            return None;
        };
        let mut args = Vec::new();
        let mut spans = Vec::new();
        for a in &items[1..] {
            match a.atom() {
                Some(t) => {
                    args.push(t.to_string());
                    spans.push(a.span());
                }
                None => {
                    self.err(
                        Code::BddlMalformed,
                        a.span(),
                        "atom arguments are names",
                        "nested lists are not allowed here",
                    );
                    return None;
                }
            }
        }
        let pspan = items[0].span();
        let Some(&(canon, arity)) = PREDICATES
            .iter()
            .chain(extra)
            .find(|(p, _)| p.eq_ignore_ascii_case(pred))
        else {
            let hint = did_you_mean(pred, PREDICATES.iter().map(|p| p.0));
            let d = self.err(
                Code::BddlUnknownPredicate,
                pspan,
                format!("unknown predicate `{pred}`"),
                "not a LIBERO predicate",
            );
            d.notes.push(format!(
                "LIBERO evaluates {}",
                PREDICATES
                    .iter()
                    .map(|p| format!("`{}`", p.0))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            if let Some(h) = hint {
                d.help = Some(format!("did you mean `{h}`?"));
            }
            return None;
        };
        if args.len() != arity {
            self.err(
                Code::BddlArity,
                e.span(),
                format!(
                    "`{canon}` takes {arity} argument{}, found {}",
                    if arity == 1 { "" } else { "s" },
                    args.len()
                ),
                format!("expected {arity}"),
            );
            return None;
        }
        Some((Atom::new(canon, args), e.span(), spans))
    }

    pub(super) fn goal(
        &mut self,
        sec: &SExpr,
        body: &[SExpr],
        out: &mut Vec<(Atom, Span, Vec<Span>)>,
    ) {
        match body {
            [] => {
                self.err(
                    Code::BddlMalformed,
                    sec.span(),
                    "`(:goal)` is empty",
                    "expected `(:goal (And ...))`",
                );
            }
            [one] => match one.head() {
                Some(h) if h.eq_ignore_ascii_case("and") => {
                    if one.list().expect("has head").len() == 1 {
                        self.err(Code::BddlMalformed, one.span(), "the goal is empty", "nothing to achieve")
                            .add_note("an empty conjunction holds from the start: the task would be solved by doing nothing");
                    }
                    for a in &one.list().expect("has head")[1..] {
                        if let Some(at) = self.atom(a) {
                            out.push(at);
                        }
                    }
                }
                Some(h)
                    if ["or", "not", "imply", "forall", "exists"]
                        .contains(&h.to_ascii_lowercase().as_str()) =>
                {
                    let hs = one.list().expect("has head")[0].span();
                    self.err(Code::BddlMalformed, hs, format!("`{h}` goals are not supported"), "only a conjunction of atoms")
                        .add_note("nsvla plans reach a conjunction of atoms: write `(And atom ...)` or a single atom");
                }
                _ => {
                    if let Some(at) = self.atom(one) {
                        out.push(at);
                    }
                }
            },
            [_, second, ..] => {
                self.err(
                    Code::BddlMalformed,
                    second.span(),
                    "`(:goal ...)` holds one expression",
                    "unexpected",
                )
                .set_help("wrap the atoms in `(And ...)`");
            }
        }
    }

    pub(super) fn scene_atoms(
        &mut self,
        init: Vec<(Atom, Span, Vec<Span>)>,
        goal: Vec<(Atom, Span, Vec<Span>)>,
    ) {
        for (in_goal, atoms) in [(false, init), (true, goal)] {
            for (atom, span, arg_spans) in atoms {
                let mut ok = true;
                for (arg, aspan) in atom.args.iter().zip(arg_spans) {
                    if self.scene.has_name(arg) {
                        continue;
                    }
                    ok = false;
                    let hint = did_you_mean(arg, self.all_names().iter().map(String::as_str));
                    let (code, label) = if in_goal {
                        (
                            Code::BddlUndeclaredInGoal,
                            "not declared: the goal cannot be checked",
                        )
                    } else {
                        (
                            Code::BddlUndeclaredInInit,
                            "not declared: this atom is dropped",
                        )
                    };
                    let dropped = self.dropped_regions.contains(arg);
                    let d = self.err(
                        code,
                        aspan,
                        format!("`{arg}` is not a declared object, fixture or region"),
                        label,
                    );
                    d.notes.push(format!("in `{atom}`"));
                    if dropped {
                        d.notes.push(format!(
                            "`{arg}` was dropped because its `:target` is not declared"
                        ));
                    }
                    if let Some(h) = hint {
                        d.help = Some(format!("did you mean `{h}`?"));
                    }
                }
                if ok {
                    if in_goal {
                        self.scene.goal.push(atom);
                        self.scene.goal_spans.push(span);
                    } else {
                        self.scene.init.push(atom);
                        self.scene.init_spans.push(span);
                    }
                }
            }
        }
    }
}
