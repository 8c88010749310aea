//! Lowering `primitive name(param: Type, ...) { alias/pre/eff/goal }`: parameters (types
//! or a closed `keyword(...)` class), aliases, preconditions with `when`, `hint` and
//! `repair`, and literals whose terms are parameters, `_` or keyword constants. Arity is
//! checked here for predicates the module itself declares (the rest in `check_against`).

use super::cursor::TermCursor;
use super::lowering::{arity_error, site, with_suggestion, Lowering};
use super::model::{UseKind, PRIMITIVE_KEYWORDS};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Diagnostic, Span};
use crate::nsv::syntax::{span_of, split_commas, Punct, Statement, Term, TermKind};
use crate::vocab::{Condition, Literal, Param, Primitive, RepairCall, Term as VTerm};
use std::collections::BTreeMap;

impl Lowering {
    pub(super) fn primitive(&mut self, s: &Statement) {
        let mut cur = TermCursor::new(s);
        let Some(t) = cur.next() else {
            self.expected(&cur, "`name(param: Type, ...)`");
            return;
        };
        let TermKind::Call { name, args, .. } = &t.kind else {
            let msg = format!("expected `name(param: Type, ...)`, found {}", t.describe());
            self.err(
                Code::NsvMalformed,
                msg,
                t.span.clone(),
                "a primitive is declared like `pick(object: Graspable)`",
            );
            return;
        };
        self.expect_end(&cur, "the primitive's parameters");
        let mut params: Vec<Param> = Vec::new();
        let mut param_spans: Vec<Span> = Vec::new();
        for item in split_commas(args) {
            let anchor = span_of(item).unwrap_or(t.span.clone());
            let mut c = TermCursor::over(item, anchor);
            let Some((pname, pspan)) = self.expect_ident(&mut c, "a parameter name") else {
                continue;
            };
            if !self.expect_punct(&mut c, Punct::Colon, "`:` and the parameter's type") {
                continue;
            }
            let mut param = Param {
                name: pname.to_string(),
                types: Vec::new(),
                aliases: Vec::new(),
                keyword: None,
            };
            match c.peek().map(|t| &t.kind) {
                Some(TermKind::Call {
                    name: k,
                    args: words,
                    ..
                }) if k.name == "keyword" => {
                    let mut wc = TermCursor::over(words, k.span.clone());
                    let ws = self.name_list(&mut wc, "a keyword");
                    param.keyword = Some(ws.into_iter().map(|(w, _)| w).collect());
                    c.next();
                }
                _ => {
                    while let Some((ty, tspan)) = self.expect_ident(&mut c, "a type") {
                        self.use_(UseKind::Type, ty, &tspan);
                        param.types.push(ty.to_string());
                        if !c.eat(Punct::Pipe) {
                            break;
                        }
                    }
                }
            }
            self.expect_end(&c, "the parameter's type");
            if let Some(i) = params.iter().position(|p| p.name == param.name) {
                let first = param_spans[i].clone();
                self.duplicate("parameter", pname, &pspan, &first);
                continue;
            }
            params.push(param);
            param_spans.push(pspan);
        }
        let mut prim = Primitive {
            name: name.name.clone(),
            params,
            pre: Vec::new(),
            effects: Vec::new(),
            goal: Vec::new(),
            doc: s.doc(),
            site: site(self.source, &name.span),
        };
        let mut alias_spans: BTreeMap<String, Span> = BTreeMap::new();
        for c in s.children() {
            match c.head.name.as_str() {
                "alias" => self.alias(c, &mut prim, &param_spans, &mut alias_spans),
                "pre" => {
                    self.no_block(c);
                    if let Some(cond) = self.condition(c, &prim) {
                        prim.pre.push(cond);
                    }
                }
                "eff" | "goal" => {
                    self.no_block(c);
                    let mut lits = Vec::new();
                    let mut cur = TermCursor::new(c);
                    for item in split_commas(&c.terms) {
                        let mut ic = TermCursor::over(item, cur.last.clone());
                        if let Some(l) = self.literal(&mut ic, &prim) {
                            lits.push(l);
                        }
                        self.expect_end(&ic, "the literal");
                        if let Some(sp) = span_of(item) {
                            cur.last = sp;
                        }
                    }
                    if c.terms.is_empty() {
                        self.expected(&cur, "a literal such as `Holding(object)`");
                    }
                    if c.head.name == "eff" {
                        prim.effects.extend(lits);
                    } else {
                        prim.goal.extend(lits);
                    }
                }
                _ => self.unknown_keyword(c, PRIMITIVE_KEYWORDS, "in a primitive"),
            }
        }
        if let Some(prev) = self.m.primitives.iter().find(|p| p.name == prim.name) {
            let first = prev.site.span.clone();
            self.duplicate("primitive", &name.name, &name.span, &first);
            return;
        }
        self.m.primitives.push(prim);
    }

    pub(super) fn alias(
        &mut self,
        c: &Statement,
        prim: &mut Primitive,
        param_spans: &[Span],
        seen: &mut BTreeMap<String, Span>,
    ) {
        self.no_block(c);
        let mut cur = TermCursor::new(c);
        let Some((pname, pspan)) = self.expect_ident(&mut cur, "a parameter name") else {
            return;
        };
        if !self.expect_punct(
            &mut cur,
            Punct::Eq,
            "`=` and the other names of the parameter",
        ) {
            return;
        }
        let keys = self.name_list(&mut cur, "an alias");
        let Some(idx) = prim.params.iter().position(|p| p.name == pname) else {
            let sugg = did_you_mean(pname, prim.params.iter().map(|p| p.name.as_str()));
            let d = Diagnostic::new(
                Code::NsvUnknownParam,
                format!("`{}` has no parameter `{pname}`", prim.name),
            )
            .at(self.source, pspan.clone(), "not a parameter");
            let d = with_suggestion(d, self.source, pspan, sugg);
            self.push(d);
            return;
        };
        for (k, ksp) in keys {
            if let Some(i) = prim.params.iter().position(|p| p.name == k) {
                let first = param_spans[i].clone();
                self.duplicate("parameter name", &k, &ksp, &first);
                continue;
            }
            if let Some(first) = seen.get(&k) {
                let first = first.clone();
                self.duplicate("alias", &k, &ksp, &first);
                continue;
            }
            seen.insert(k.clone(), ksp);
            prim.params[idx].aliases.push(k);
        }
    }

    /// `pre LITERAL [when PARAM: TYPE] [unless LITERAL] [hint "text"] [repair OP(args)]`.
    pub(super) fn condition(&mut self, c: &Statement, prim: &Primitive) -> Option<Condition> {
        let mut cur = TermCursor::new(c);
        let literal = self.literal(&mut cur, prim);
        let mut when = None;
        let mut unless = None;
        let mut hint = None;
        let mut repair = None;
        while !cur.at_end() {
            if let Some(wspan) = cur.eat_word("when") {
                if when.is_some() {
                    self.err(
                        Code::NsvMalformed,
                        "a precondition has one `when`",
                        wspan,
                        "second `when`",
                    );
                }
                let Some((p, psp)) = self.expect_ident(&mut cur, "a parameter name after `when`")
                else {
                    break;
                };
                if !self.expect_punct(&mut cur, Punct::Colon, "`:` and a type") {
                    break;
                }
                let Some((ty, tsp)) = self.expect_ident(&mut cur, "a type") else {
                    break;
                };
                self.use_(UseKind::Type, ty, &tsp);
                if prim.param(p).is_none() {
                    let sugg = did_you_mean(p, prim.params.iter().map(|p| p.name.as_str()));
                    let d = Diagnostic::new(
                        Code::NsvWhenUnknownParam,
                        format!(
                            "`when` names `{p}`, which is not a parameter of `{}`",
                            prim.name
                        ),
                    )
                    .at(self.source, psp.clone(), "not a parameter");
                    let d = with_suggestion(d, self.source, psp, sugg);
                    self.push(d);
                } else {
                    let canonical = prim.param(p).map(|q| q.name.clone()).unwrap_or_default();
                    when = Some((canonical, ty.to_string()));
                }
            } else if let Some(uspan) = cur.eat_word("unless") {
                if unless.is_some() {
                    self.err(
                        Code::NsvMalformed,
                        "a precondition has one `unless`",
                        uspan,
                        "second `unless`",
                    );
                }
                match self.literal(&mut cur, prim) {
                    Some(l) => unless = Some(l),
                    None => break,
                }
            } else if let Some(hspan) = cur.eat_word("hint") {
                if hint.is_some() {
                    self.err(
                        Code::NsvMalformed,
                        "a precondition has one `hint`",
                        hspan,
                        "second `hint`",
                    );
                }
                match cur.peek().and_then(Term::string) {
                    Some(text) => {
                        hint = Some(text.to_string());
                        cur.next();
                    }
                    None => {
                        self.expected(&cur, "the hint's text in quotes");
                        break;
                    }
                }
            } else if let Some(rspan) = cur.eat_word("repair") {
                if repair.is_some() {
                    self.err(
                        Code::NsvMalformed,
                        "a precondition has one `repair`",
                        rspan,
                        "second `repair`",
                    );
                }
                match self.repair_call(&mut cur, prim) {
                    Some(r) => repair = Some(r),
                    None => break,
                }
            } else {
                self.expected(
                    &cur,
                    "`when PARAM: TYPE`, `unless LITERAL`, `hint \"text\"` or `repair OP(args)`",
                );
                break;
            }
        }
        Some(Condition {
            literal: literal?,
            when,
            unless,
            hint,
            repair,
        })
    }

    /// `repair OP(param, ...)`: the step the checker may insert to make a precondition hold.
    pub(super) fn repair_call(
        &mut self,
        cur: &mut TermCursor,
        prim: &Primitive,
    ) -> Option<RepairCall> {
        let Some(t) = cur.peek() else {
            self.expected(
                cur,
                "a primitive call such as `pick(object)` after `repair`",
            );
            return None;
        };
        let TermKind::Call { name, args, .. } = &t.kind else {
            let msg = format!(
                "expected a primitive call such as `pick(object)`, found {}",
                t.describe()
            );
            self.err(Code::NsvMalformed, msg, t.span.clone(), "not a call");
            cur.next();
            return None;
        };
        cur.next();
        self.use_(UseKind::Primitive, &name.name, &name.span);
        let mut terms = Vec::new();
        for item in &split_commas(args) {
            match item {
                [Term {
                    kind: TermKind::Ident(x),
                    span,
                }] => match prim.params.iter().find(|p| &p.name == x) {
                    Some(p) => terms.push(VTerm::Param(p.name.clone())),
                    None => {
                        let sugg = did_you_mean(x, prim.params.iter().map(|p| p.name.as_str()));
                        let d = Diagnostic::new(
                            Code::NsvUnknownTerm,
                            format!("`{x}` is not a parameter of `{}`", prim.name),
                        )
                        .at(self.source, span.clone(), "unknown name");
                        let d = with_suggestion(d, self.source, span.clone(), sugg);
                        self.push(d);
                    }
                },
                _ => {
                    let span = span_of(item).unwrap_or(t.span.clone());
                    self.err(
                        Code::NsvMalformed,
                        "expected a parameter name",
                        span,
                        "a repair's argument is one parameter",
                    );
                }
            }
        }
        Some(RepairCall {
            op: name.name.clone(),
            args: terms,
        })
    }

    /// `[!]Pred(term, ...)` in a primitive: terms are parameters, `_` or constants.
    pub(super) fn literal(&mut self, cur: &mut TermCursor, prim: &Primitive) -> Option<Literal> {
        let negated = cur.eat(Punct::Bang);
        let Some(t) = cur.peek() else {
            self.expected(cur, "a literal such as `Holding(object)`");
            return None;
        };
        let TermKind::Call { name, args, .. } = &t.kind else {
            let hint = match t.ident() {
                Some(n) => format!("write `{n}()` for a predicate with no arguments"),
                None => "a literal is `Pred(arg, ...)`, or `!Pred(arg, ...)` to delete it".into(),
            };
            let msg = format!(
                "expected a literal such as `Holding(object)`, found {}",
                t.describe()
            );
            let d = Diagnostic::new(Code::NsvMalformed, msg)
                .at(self.source, t.span.clone(), "not a literal")
                .with_help(hint);
            self.push(d);
            cur.next();
            return None;
        };
        cur.next();
        let mut terms = Vec::new();
        let items = split_commas(args);
        for item in &items {
            match item {
                [Term {
                    kind: TermKind::Ident(x),
                    span,
                }] => {
                    if x == "_" {
                        terms.push(VTerm::Wildcard);
                    } else if let Some(p) = prim.params.iter().find(|p| &p.name == x) {
                        terms.push(VTerm::Param(p.name.clone()));
                    } else if prim
                        .params
                        .iter()
                        .any(|p| p.keyword.as_ref().is_some_and(|ws| ws.contains(x)))
                    {
                        terms.push(VTerm::Const(x.clone()));
                    } else {
                        let sugg = did_you_mean(x, prim.params.iter().map(|p| p.name.as_str()));
                        let d = Diagnostic::new(
                            Code::NsvUnknownTerm,
                            format!(
                                "`{x}` is not a parameter of `{}`, `_` or a constant",
                                prim.name
                            ),
                        )
                        .at(self.source, span.clone(), "unknown name")
                        .with_note(format!(
                            "the parameters are: {}",
                            prim.params
                                .iter()
                                .map(|p| p.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ));
                        let d = with_suggestion(d, self.source, span.clone(), sugg);
                        self.push(d);
                        terms.push(VTerm::Const(x.clone()));
                    }
                }
                [Term {
                    kind: TermKind::Str(v),
                    ..
                }] => terms.push(VTerm::Const(v.clone())),
                _ => {
                    let span = span_of(item).unwrap_or(t.span.clone());
                    self.err(
                        Code::NsvMalformed,
                        "expected a parameter, `_` or a constant",
                        span,
                        "a literal's argument is one name",
                    );
                }
            }
        }
        self.check_arity(&name.name, items.len(), &name.span);
        Some(Literal {
            negated,
            pred: name.name.clone(),
            args: terms,
        })
    }

    /// Record a predicate use; check its arity now if the module declares it.
    pub(super) fn check_arity(&mut self, pred: &str, arity: usize, span: &Span) {
        self.use_(UseKind::Predicate { arity }, pred, span);
        if let Some(p) = self.m.predicates.iter().find(|p| p.name == pred) {
            if p.params.len() != arity {
                let d = arity_error(self.source, p, arity, span.clone()).with_label(
                    self.source,
                    p.site.span.clone(),
                    "declared here",
                );
                self.push(d);
            }
        }
    }
}
