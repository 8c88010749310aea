//! Lowering scenes: `scene "path"` / `scene NAME = "path"` become [`SceneImport`]s, `scene
//! NAME { ... }` an inline [`Scene`] (entities, regions with ranges and yaw, `init`/`goal`
//! atoms, language, objects of interest). Names are declared before atoms are read, so an
//! atom may name what is declared below it; an atom naming something undeclared is dropped
//! with `E0812`, unless it may be a keyword of a predicate declared elsewhere (then it is a
//! [`UseKind::AtomArg`] for `check_against`).

use super::cursor::TermCursor;
use super::lowering::{site, with_suggestion, Lowering};
use super::model::{SceneImport, SceneRef, UseKind, SCENE_KEYWORDS};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Diagnostic, Span};
use crate::nsv::syntax::{span_of, split_commas, Punct, Statement, Term, TermKind};
use crate::scene::{Atom, Entity, EntityKind, Region, Scene};
use crate::vocab::CategoryKind;
use std::collections::{BTreeMap, BTreeSet};

impl Lowering {
    pub(super) fn scene(&mut self, s: &Statement) {
        let mut cur = TermCursor::new(s);
        match cur.peek().map(|t| &t.kind) {
            Some(TermKind::Str(path)) => {
                let t = cur.next().expect("peeked");
                self.no_block(s);
                self.expect_end(&cur, "the scene's path");
                self.import(None, path, t.span.clone(), s);
            }
            Some(TermKind::Ident(_)) => {
                let (name, nspan) = self
                    .expect_ident(&mut cur, "the scene's name")
                    .expect("peeked");
                if cur.eat(Punct::Eq) {
                    self.no_block(s);
                    match cur.peek().map(|t| &t.kind) {
                        Some(TermKind::Str(path)) => {
                            let t = cur.next().expect("peeked");
                            self.expect_end(&cur, "the scene's path");
                            self.import(Some((name.to_string(), nspan)), path, t.span.clone(), s);
                        }
                        _ => self.expected(&cur, "the path of a scene file in quotes"),
                    }
                    return;
                }
                self.expect_end(&cur, "the scene's name");
                if s.block.is_none() {
                    let d = Diagnostic::new(Code::NsvMalformed, format!("scene `{name}` has no body"))
                        .at(self.source, nspan, "expected `{` after the name")
                        .with_help("declare it with `scene NAME { ... }`, or import a file with `scene NAME = \"path\"`");
                    self.push(d);
                    return;
                }
                self.inline_scene(s, name, nspan);
            }
            _ => self.expected(&cur, "a scene name, or the path of a scene file in quotes"),
        }
    }

    pub(super) fn scene_ids(&self) -> Vec<String> {
        let mut ids: Vec<String> = self.m.scenes.iter().map(|sc| sc.id.clone()).collect();
        ids.extend(self.m.imports.iter().map(SceneImport::id));
        ids
    }

    pub(super) fn scene_first_site(&self, id: &str) -> Option<Span> {
        if let Some(i) = self.m.scenes.iter().position(|sc| sc.id == id) {
            return Some(self.scene_name_spans.get(i).cloned().unwrap_or_default());
        }
        self.m
            .imports
            .iter()
            .find(|i| i.id() == id)
            .map(|i| i.name_span.clone().unwrap_or(i.path_span.clone()))
    }

    pub(super) fn import(
        &mut self,
        name: Option<(String, Span)>,
        path: &str,
        path_span: Span,
        s: &Statement,
    ) {
        let imp = SceneImport {
            name: name.as_ref().map(|n| n.0.clone()),
            name_span: name.as_ref().map(|n| n.1.clone()),
            path: path.to_string(),
            path_span: path_span.clone(),
            span: s.span.clone(),
            doc: s.doc(),
        };
        let id = imp.id();
        if let Some(first) = self.scene_first_site(&id) {
            let at = imp.name_span.clone().unwrap_or(path_span);
            self.duplicate("scene", &id, &at, &first);
            return;
        }
        self.m.imports.push(imp);
        self.current_scene = Some(SceneRef::Import(self.m.imports.len() - 1));
    }
    pub(super) fn inline_scene(&mut self, s: &Statement, name: &str, nspan: Span) {
        if let Some(first) = self.scene_first_site(name) {
            self.duplicate("scene", name, &nspan, &first);
            return;
        }
        let scene_index = self.m.scenes.len();
        let mut sc = Scene {
            id: name.to_string(),
            source: Some(self.source),
            ..Scene::default()
        };
        // Names first (entities, then regions), so atoms may name what is declared below.
        let mut names: BTreeMap<String, Span> = BTreeMap::new();
        let mut malformed: BTreeSet<String> = BTreeSet::new();
        let mut region_stmts = Vec::new();
        for c in s.children() {
            match c.head.name.as_str() {
                "fixture" | "object" => self.scene_entity(c, &mut sc, &mut names, &mut malformed),
                "region" => region_stmts.push(c),
                _ => {}
            }
        }
        for c in region_stmts {
            if let Some(r) = self.scene_region(c, &sc, &malformed) {
                if let Some(first) = names.get(&r.name) {
                    let first = first.clone();
                    let sp = r.span.clone().unwrap_or_default();
                    self.duplicate("scene name", &r.name, &sp, &first);
                    continue;
                }
                names.insert(r.name.clone(), r.span.clone().unwrap_or_default());
                sc.regions.push(r);
            }
        }
        let mut language_span: Option<Span> = None;
        for c in s.children() {
            match c.head.name.as_str() {
                "fixture" | "object" | "region" => {}
                "init" | "goal" => {
                    self.no_block(c);
                    let atoms = self.scene_atoms(c, &names, scene_index, name);
                    // Atom spans go to `init_spans`/`goal_spans` (parallel to the atoms)
                    // so that grounding can point at "initialised here".
                    for (a, sp) in atoms {
                        if c.head.name == "init" {
                            sc.init.push(a);
                            sc.init_spans.push(sp);
                        } else {
                            sc.goal.push(a);
                            sc.goal_spans.push(sp);
                        }
                    }
                }
                "language" | "problem" => self.scene_text(c, &mut sc, &mut language_span),
                "interest" => {
                    self.no_block(c);
                    let mut cur = TermCursor::new(c);
                    for (n, nsp) in self.name_list(&mut cur, "an entity") {
                        if names.contains_key(&n) {
                            self.use_(UseKind::SceneName { scene: scene_index }, &n, &nsp);
                            sc.obj_of_interest.push(n);
                        } else {
                            self.unknown_scene_name(&n, nsp, &names, name);
                        }
                    }
                }
                _ => self.unknown_keyword(c, SCENE_KEYWORDS, "in a scene"),
            }
        }
        self.m.scene_sites.push(site(self.source, &nspan));
        self.scene_name_spans.push(nspan);
        self.m.scenes.push(sc);
        self.current_scene = Some(SceneRef::Inline(scene_index));
    }

    /// `fixture NAME: CATEGORY` / `object NAME: CATEGORY` in scene `sc`. A malformed one
    /// still declares its name (in `malformed`), so atoms naming it cause no `E0812`.
    fn scene_entity(
        &mut self,
        c: &Statement,
        sc: &mut Scene,
        names: &mut BTreeMap<String, Span>,
        malformed: &mut BTreeSet<String>,
    ) {
        self.no_block(c);
        let mut cur = TermCursor::new(c);
        let Some((n, nsp)) = self.expect_ident(&mut cur, "the entity's name") else {
            return;
        };
        // A malformed entity still declares its name (no cascades of E0812).
        malformed.insert(n.to_string());
        if !self.expect_punct(&mut cur, Punct::Colon, "`:` and the entity's category") {
            return;
        }
        let Some((cat, csp)) = self.expect_ident(&mut cur, "a category") else {
            return;
        };
        self.expect_end(&cur, "the entity's category");
        let kind = if c.head.name == "fixture" {
            EntityKind::Fixture
        } else {
            EntityKind::Object
        };
        let ckind = if kind == EntityKind::Fixture {
            CategoryKind::Fixture
        } else {
            CategoryKind::Object
        };
        self.use_(UseKind::Category { kind: ckind }, cat, &csp);
        if let Some(first) = names.get(n) {
            let first = first.clone();
            self.duplicate("scene name", n, &nsp, &first);
            return;
        }
        names.insert(n.to_string(), nsp.clone());
        let e = Entity {
            name: n.to_string(),
            category: cat.to_string(),
            kind,
            span: Some(nsp),
        };
        if kind == EntityKind::Fixture {
            sc.fixtures.push(e);
        } else {
            sc.objects.push(e);
        }
    }

    /// `language "..."` / `problem "..."` in scene `sc` (one `language` per scene).
    fn scene_text(&mut self, c: &Statement, sc: &mut Scene, language_span: &mut Option<Span>) {
        self.no_block(c);
        let mut cur = TermCursor::new(c);
        let Some(t) = cur.peek().filter(|t| t.string().is_some()) else {
            self.expected(&cur, "a string");
            return;
        };
        cur.next();
        self.expect_end(&cur, "the string");
        let text = t.string().expect("checked").to_string();
        if c.head.name == "language" {
            if let Some(first) = language_span.as_ref() {
                let first = first.clone();
                self.duplicate("scene language", "language", &c.head.span, &first);
                return;
            }
            *language_span = Some(c.head.span.clone());
            sc.language = Some(text);
            sc.language_span = Some(t.span.clone());
        } else {
            sc.problem = Some(text);
        }
    }

    pub(super) fn unknown_scene_name(
        &mut self,
        n: &str,
        span: Span,
        names: &BTreeMap<String, Span>,
        scene: &str,
    ) {
        let sugg = did_you_mean(n, names.keys().map(String::as_str));
        let d = Diagnostic::new(
            Code::NsvUnknownSceneName,
            format!("scene `{scene}` has no entity or region `{n}`"),
        )
        .at(self.source, span.clone(), "not declared in the scene");
        let d = with_suggestion(d, self.source, span, sugg);
        self.push(d);
    }

    /// `region NAME on TARGET [ranges (x0, y0, x1, y1)...] [yaw (min, max)]`.
    pub(super) fn scene_region(
        &mut self,
        c: &Statement,
        sc: &Scene,
        malformed: &BTreeSet<String>,
    ) -> Option<Region> {
        self.no_block(c);
        let mut cur = TermCursor::new(c);
        let (local, lspan) = self.expect_ident(&mut cur, "the region's name")?;
        if cur.eat_word("on").is_none() {
            self.expected(&cur, "`on` and the entity the region belongs to");
            return None;
        }
        let (target, tspan) = self.expect_ident(&mut cur, "the entity the region belongs to")?;
        if malformed.contains(target) && sc.entity(target).is_none() {
            return None;
        }
        if sc.entity(target).is_none() {
            let ents: BTreeMap<String, Span> = sc
                .entities()
                .map(|e| (e.name.clone(), e.span.clone().unwrap_or_default()))
                .collect();
            self.unknown_scene_name(target, tspan, &ents, &sc.id);
            return None;
        }
        let scene_index = self.m.scenes.len();
        self.use_(UseKind::SceneName { scene: scene_index }, target, &tspan);
        let mut region = Region {
            name: format!("{target}_{local}"),
            local: local.to_string(),
            target: target.to_string(),
            ranges: Vec::new(),
            yaw: None,
            span: Some(lspan),
        };
        while !cur.at_end() {
            // `ranges(...)` / `yaw(...)` written as calls are accepted too.
            if let Some(Term {
                kind: TermKind::Call { name: n, args, .. },
                span,
            }) = cur.peek()
            {
                if n.name == "ranges" || n.name == "yaw" {
                    cur.next();
                    if n.name == "ranges" {
                        if let Some(v) =
                            self.numbers::<4>(args, span, "a rectangle `(x0, y0, x1, y1)`")
                        {
                            region.ranges.push(v);
                        }
                        self.more_ranges(&mut cur, &mut region);
                    } else if let Some(v) =
                        self.numbers::<2>(args, span, "a yaw range `(min, max)`")
                    {
                        region.yaw = Some(v);
                    }
                    continue;
                }
            }
            if cur.eat_word("ranges").is_some() {
                if !self.more_ranges(&mut cur, &mut region) {
                    self.expected(&cur, "a rectangle `(x0, y0, x1, y1)`");
                    break;
                }
            } else if cur.eat_word("yaw").is_some() {
                match cur.peek() {
                    Some(
                        t @ Term {
                            kind: TermKind::Group { terms, .. },
                            ..
                        },
                    ) => {
                        cur.next();
                        if let Some(v) =
                            self.numbers::<2>(terms, &t.span, "a yaw range `(min, max)`")
                        {
                            region.yaw = Some(v);
                        }
                    }
                    _ => {
                        self.expected(&cur, "a yaw range `(min, max)`");
                        break;
                    }
                }
            } else {
                self.expected(&cur, "`ranges (x0, y0, x1, y1)` or `yaw (min, max)`");
                break;
            }
        }
        Some(region)
    }

    /// Rectangles `(x0, y0, x1, y1)` (optionally comma-separated) at the cursor. False if
    /// there was none.
    pub(super) fn more_ranges(&mut self, cur: &mut TermCursor, region: &mut Region) -> bool {
        let mut any = false;
        while let Some(t) = cur.peek() {
            if t.is_punct(Punct::Comma) && any {
                cur.next();
                continue;
            }
            let TermKind::Group { terms, .. } = &t.kind else {
                break;
            };
            cur.next();
            if let Some(v) = self.numbers::<4>(terms, &t.span, "a rectangle `(x0, y0, x1, y1)`") {
                region.ranges.push(v);
            }
            any = true;
        }
        any
    }
    /// Exactly `N` comma-separated numbers (the inside of a group spanning `span`).
    pub(super) fn numbers<const N: usize>(
        &mut self,
        terms: &[Term],
        span: &Span,
        what: &str,
    ) -> Option<[f64; N]> {
        let items = split_commas(terms);
        let mut out = [0.0; N];
        let mut ok = items.len() == N;
        for (i, item) in items.iter().enumerate() {
            match item {
                [Term {
                    kind: TermKind::Number(n),
                    ..
                }] => match n.parse::<f64>() {
                    Ok(v) if v.is_finite() => {
                        if i < N {
                            out[i] = v;
                        }
                    }
                    _ => ok = false,
                },
                _ => ok = false,
            }
        }
        if !ok {
            let msg = format!("expected {what}: {N} numbers separated by commas");
            self.err(
                Code::NsvMalformed,
                msg,
                span.clone(),
                format!("expected {N} numbers"),
            );
            return None;
        }
        Some(out)
    }

    /// `init On(a, b), Open(c)` in a scene: predicate uses, names checked against the scene.
    /// Atoms naming something undeclared are dropped (with a diagnostic).
    pub(super) fn scene_atoms(
        &mut self,
        c: &Statement,
        names: &BTreeMap<String, Span>,
        scene_index: usize,
        scene_name: &str,
    ) -> Vec<(Atom, Span)> {
        let mut out = Vec::new();
        let cur = TermCursor::new(c);
        if c.terms.is_empty() {
            self.expected(&cur, "an atom such as `On(a, b)`");
        }
        for item in split_commas(&c.terms) {
            let anchor = span_of(item).unwrap_or(c.head.span.clone());
            let mut ic = TermCursor::over(item, anchor.clone());
            let Some((atom, arg_spans, aspan)) = self.atom(&mut ic) else {
                continue;
            };
            self.expect_end(&ic, "the atom");
            let decl = self
                .m
                .predicates
                .iter()
                .find(|p| p.name == atom.pred)
                .cloned();
            let mut ok = true;
            for (i, (arg, sp)) in atom.args.iter().zip(arg_spans.iter()).enumerate() {
                if names.contains_key(arg) {
                    self.use_(UseKind::SceneName { scene: scene_index }, arg, sp);
                    continue;
                }
                match &decl {
                    Some(p) => {
                        let kw = p.keywords.get(i).cloned().flatten();
                        if !kw.as_ref().is_some_and(|ws| ws.contains(arg)) {
                            self.unknown_scene_name(arg, sp.clone(), names, scene_name);
                            ok = false;
                        }
                    }
                    None => {
                        // Maybe a keyword of a predicate declared elsewhere: decided in
                        // `check_against`.
                        self.use_(
                            UseKind::AtomArg {
                                pred: atom.pred.clone(),
                                index: i,
                                scene: scene_index,
                            },
                            arg,
                            sp,
                        );
                    }
                }
            }
            if ok {
                out.push((atom, aspan));
            }
        }
        out
    }

    /// `Pred(a, b)` with name arguments (scene atoms, expected goals); `!` is rejected.
    pub(super) fn atom(&mut self, cur: &mut TermCursor) -> Option<(Atom, Vec<Span>, Span)> {
        if let Some(b) = cur.peek().filter(|t| t.is_punct(Punct::Bang)) {
            let sp = b.span.clone();
            self.err(
                Code::NsvMalformed,
                "an atom cannot be negated here",
                sp,
                "remove the `!`",
            );
            cur.next();
        }
        let Some(t) = cur.peek() else {
            self.expected(cur, "an atom such as `On(a, b)`");
            return None;
        };
        let TermKind::Call { name, args, .. } = &t.kind else {
            self.expected(cur, "an atom such as `On(a, b)`");
            cur.next();
            return None;
        };
        cur.next();
        let items = split_commas(args);
        let mut names = Vec::new();
        let mut spans = Vec::new();
        for item in &items {
            match item {
                [Term {
                    kind: TermKind::Ident(x),
                    span,
                }] => {
                    names.push(x.clone());
                    spans.push(span.clone());
                }
                _ => {
                    let span = span_of(item).unwrap_or(t.span.clone());
                    self.err(
                        Code::NsvMalformed,
                        "expected a name",
                        span,
                        "an atom's argument is one name",
                    );
                    return None;
                }
            }
        }
        self.check_arity(&name.name, items.len(), &name.span);
        Some((Atom::new(name.name.clone(), names), spans, t.span.clone()))
    }
}
