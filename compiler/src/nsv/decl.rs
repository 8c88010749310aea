//! Declarations (layer 2 of grammar/nsv.md): the meaning of each statement, decided by
//! its head keyword.
//!
//! - [`lower`] turns a statement tree into a [`Module`]: vocabulary declarations (types,
//!   predicates, primitives, categories, lexicon), inline scenes, scene imports, plans and
//!   tests. It checks everything that needs only the module itself (structure, duplicates,
//!   literal terms, `when` parameters, scene-internal names, plan/test shapes, arity of
//!   predicates declared in the module) and records every reference to a vocabulary name
//!   as a [`Use`] with its span.
//! - [`check_against`] checks the [`Use`]s and the plan steps against a base
//!   [`Vocabulary`] plus the module (unknown types, predicates, primitives, categories and
//!   word classes; arity; frame items; plan-step arguments). Call it with
//!   `Vocabulary::default()` to check a module on its own.
//! - [`Vocabulary::extend`] adds a module's declarations to a vocabulary (duplicates with
//!   the base are errors) and resolves frames into [`Frame`]s.
//!
//! A driver runs `parse`, `lower`, `check_against(&module, &base)`, then
//! `base.extend(&module)`. After `lower` and `check_against` report no error, every
//! scene of the module keeps the scene model's invariant (unique names; atoms name only
//! declared entities and regions, or declared keywords).
//!
//! Nothing here reads files: `scene "path.bddl"` becomes a [`SceneImport`] for the driver.

use super::lexer::escape;
use super::syntax::{span_of, split_commas, File, Punct, Statement, Term, TermKind};
use crate::diag::suggest::did_you_mean;
use crate::diag::{Code, Diagnostic, SourceId, Span};
use crate::scene::{Atom, Entity, EntityKind, Region, Scene};
use crate::vocab::{
    Category, CategoryKind, Condition, DeclSite, Frame, FrameItem, Lexicon, Literal, Param,
    PredicateDecl, Primitive, RegionDecl, RepairCall, Term as VTerm, TypeDecl, Vocabulary,
    WordClass,
};
use std::collections::{BTreeMap, BTreeSet};

/// Head keywords of top-level statements.
pub const TOP_KEYWORDS: &[&str] = &[
    "type",
    "predicate",
    "primitive",
    "category",
    "verb",
    "relation",
    "particle",
    "filler",
    "word",
    "frame",
    "scene",
    "plan",
    "test",
];
/// Head keywords inside `primitive { }`.
pub const PRIMITIVE_KEYWORDS: &[&str] = &["alias", "pre", "eff", "goal"];
/// Head keywords inside `category { }`.
pub const CATEGORY_KEYWORDS: &[&str] = &["noun", "attr", "region"];
/// Head keywords inside a category's `region { }`.
pub const REGION_KEYWORDS: &[&str] = &["noun", "attr", "joint", "default", "relation"];
/// Head keywords inside `scene NAME { }`.
pub const SCENE_KEYWORDS: &[&str] = &[
    "fixture", "object", "region", "init", "goal", "language", "problem", "interest",
];
/// Head keywords inside `test "..." { }`.
pub const TEST_KEYWORDS: &[&str] = &["compile", "check", "expect", "scene"];
/// The words after `expect`.
pub const EXPECT_KINDS: &[&str] = &["plan", "ops", "goal", "error", "warning", "note", "valid"];

/// What one `.nsv` file declares.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Module {
    pub source: SourceId,
    pub types: Vec<TypeDecl>,
    pub predicates: Vec<PredicateDecl>,
    pub primitives: Vec<Primitive>,
    pub categories: Vec<Category>,
    /// Word classes and fillers. `lexicon.frames` stays empty: frames are in
    /// [`Module::frames`] until [`Vocabulary::extend`] resolves them.
    pub lexicon: Lexicon,
    pub frames: Vec<FrameDecl>,
    /// Inline `scene NAME { ... }` declarations (`origin` is left `None`: the driver knows
    /// the path; `source` is the module's source).
    pub scenes: Vec<Scene>,
    /// Parallel to `scenes`: where each scene's name is.
    pub scene_sites: Vec<DeclSite>,
    /// `scene "path"` and `scene NAME = "path"`.
    pub imports: Vec<SceneImport>,
    pub plans: Vec<PlanDecl>,
    pub tests: Vec<TestDecl>,
    /// Every reference to a vocabulary name, in source order (for [`check_against`],
    /// hover and go-to-definition).
    pub uses: Vec<Use>,
}

/// `frame OP = VERBCLASS item...` before resolution.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameDecl {
    pub op: String,
    pub op_span: Span,
    pub verb: String,
    pub verb_span: Span,
    pub items: Vec<(String, Span)>,
    pub site: DeclSite,
}

/// `scene "path.bddl"` or `scene NAME = "path.bddl"`: a scene for the driver to load.
/// The path is as written (relative to the `.nsv` file).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneImport {
    pub name: Option<String>,
    pub name_span: Option<Span>,
    pub path: String,
    /// The string literal, quotes included.
    pub path_span: Span,
    /// The whole statement.
    pub span: Span,
    pub doc: Option<String>,
}

impl SceneImport {
    /// The name tests use for it (`scene NAME` in a test): the declared name, else the
    /// file stem of the path (which is also the BDDL importer's scene id).
    pub fn id(&self) -> String {
        if let Some(n) = &self.name {
            return n.clone();
        }
        let file = self.path.rsplit(['/', '\\']).next().unwrap_or(&self.path);
        file.rsplit_once('.')
            .map(|(stem, _)| stem)
            .filter(|s| !s.is_empty())
            .unwrap_or(file)
            .to_string()
    }
}

/// The scene a plan or test refers to: an index into [`Module::scenes`] or
/// [`Module::imports`]. `None` where one is optional means "no scene declared above":
/// the driver's default scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneRef {
    Inline(usize),
    Import(usize),
}

/// `plan NAME { steps }`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanDecl {
    pub name: String,
    pub steps: Vec<PlanStep>,
    /// The last scene declared above the plan.
    pub scene: Option<SceneRef>,
    pub doc: Option<String>,
    pub site: DeclSite,
    /// The whole statement.
    pub span: Span,
}

/// `place_on porcelain_mug_1 plate_1` or `place_on object: a, support: b`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanStep {
    pub op: String,
    pub op_span: Span,
    pub args: Vec<PlanArg>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct PlanArg {
    /// `Some` for a named argument `param: value`.
    pub param: Option<(String, Span)>,
    pub value: String,
    pub value_span: Span,
}

/// `test "name" { action; expect ... }`.
#[derive(Clone, Debug, PartialEq)]
pub struct TestDecl {
    pub name: String,
    /// The name's string literal.
    pub name_span: Span,
    /// `None` only when the test is malformed (an `E0816` was reported).
    pub action: Option<TestAction>,
    pub expects: Vec<Expect>,
    /// `scene NAME` in the test, else the last scene declared above it.
    pub scene: Option<SceneRef>,
    pub doc: Option<String>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TestAction {
    /// `compile "instruction"`; `span` is the string literal, quotes included.
    Compile { instruction: String, span: Span },
    /// `check PLAN`; the plan is declared in the module.
    Check { plan: String, span: Span },
}

/// One `expect ...` statement.
#[derive(Clone, Debug, PartialEq)]
pub struct Expect {
    pub kind: ExpectKind,
    /// The whole statement.
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExpectKind {
    /// `expect plan NAME`: the result equals the declared plan.
    Plan {
        name: String,
        name_span: Span,
    },
    /// `expect plan { steps }`.
    Steps(Vec<PlanStep>),
    /// `expect ops pick, place_on`: the ops of the result, in order.
    Ops(Vec<(String, Span)>),
    /// `expect goal On(a, b), ...`: every atom is in the goal.
    Goal(Vec<(Atom, Span)>),
    /// `expect error CODE [at "text"]`.
    Error {
        code: Code,
        code_span: Span,
        at: Option<(String, Span)>,
    },
    Warning {
        code: Code,
        code_span: Span,
    },
    Note {
        code: Code,
        code_span: Span,
    },
    /// `expect valid`: no errors.
    Valid,
}

/// A reference to a vocabulary name.
#[derive(Clone, Debug, PartialEq)]
pub struct Use {
    pub kind: UseKind,
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum UseKind {
    /// An affordance type.
    Type,
    /// A predicate applied to `arity` arguments.
    Predicate { arity: usize },
    /// A primitive (frame op, plan step op, `expect ops`).
    Primitive,
    /// The category of a scene entity declared as `kind`.
    Category { kind: CategoryKind },
    /// The verb class of a frame.
    VerbClass,
    /// A frame item: a parameter of `op` or a word class.
    FrameItem { op: String },
    /// Argument `index` of a `pred` atom in scene `scene` (index into
    /// [`Module::scenes`]) that is not a name of the scene: valid only as a keyword the
    /// predicate declares.
    AtomArg {
        pred: String,
        index: usize,
        scene: usize,
    },
    /// An entity or region of inline scene `scene` (index into [`Module::scenes`]), named
    /// in the scene's own statements (region targets, atoms, `interest`). Checked by
    /// `lower`; recorded for the editor.
    SceneName { scene: usize },
    /// A scene named by a test (`scene NAME`).
    Scene,
    /// A plan named by a test (`check NAME`, `expect plan NAME`).
    Plan,
}

/// Lower a parsed file.
pub fn lower(file: &File, source: SourceId) -> (Module, Vec<Diagnostic>) {
    let mut l = Lower {
        source,
        m: Module {
            source,
            ..Module::default()
        },
        diags: Vec::new(),
        current_scene: None,
        scene_name_spans: Vec::new(),
    };
    let mut pending_plans: Vec<(String, Span)> = Vec::new();
    for s in &file.statements {
        l.top(s, &mut pending_plans);
    }
    // Plans may be declared after the tests that name them.
    for (name, span) in pending_plans {
        if !l.m.plans.iter().any(|p| p.name == name) {
            let cands: Vec<&str> = l.m.plans.iter().map(|p| p.name.as_str()).collect();
            let sugg = did_you_mean(&name, cands);
            let d = Diagnostic::new(
                Code::NsvUnknownPlan,
                format!("no plan named `{name}` in this file"),
            )
            .at(source, span.clone(), "not a plan of this file");
            l.diags.push(with_suggestion(d, source, span, sugg));
        }
    }
    (l.m, l.diags)
}

/// Attach a did-you-mean as a machine-applicable fix (renderers show it as help:
/// "did you mean: `name`").
fn with_suggestion(
    mut d: Diagnostic,
    source: SourceId,
    span: Span,
    sugg: Option<String>,
) -> Diagnostic {
    if let Some(s) = sugg {
        d = d.with_fix(source, span, s, "did you mean");
    }
    d
}

struct Lower {
    source: SourceId,
    m: Module,
    diags: Vec<Diagnostic>,
    current_scene: Option<SceneRef>,
    /// The name span of each inline scene (the scene model has no field for it).
    scene_name_spans: Vec<Span>,
}

/// A cursor over a statement's terms.
struct Cur<'t> {
    ts: &'t [Term],
    i: usize,
    /// The span to point at when the terms run out: the head, then the last term read.
    last: Span,
    /// Set once a problem was reported, so that leftovers are not reported again.
    failed: std::cell::Cell<bool>,
}

impl<'t> Cur<'t> {
    fn new(s: &'t Statement) -> Self {
        Cur {
            ts: &s.terms,
            i: 0,
            last: s.head.span.clone(),
            failed: Default::default(),
        }
    }
    fn over(ts: &'t [Term], anchor: Span) -> Self {
        Cur {
            ts,
            i: 0,
            last: anchor,
            failed: Default::default(),
        }
    }
    fn peek(&self) -> Option<&'t Term> {
        self.ts.get(self.i)
    }
    fn next(&mut self) -> Option<&'t Term> {
        let t = self.ts.get(self.i)?;
        self.i += 1;
        self.last = t.span.clone();
        Some(t)
    }
    fn at_end(&self) -> bool {
        self.i >= self.ts.len()
    }
    fn eat(&mut self, p: Punct) -> bool {
        if self.peek().is_some_and(|t| t.is_punct(p)) {
            self.next();
            true
        } else {
            false
        }
    }
    fn eat_word(&mut self, w: &str) -> Option<Span> {
        if self.peek().and_then(Term::ident) == Some(w) {
            self.next().map(|t| t.span.clone())
        } else {
            None
        }
    }
    fn rest(&self) -> &'t [Term] {
        &self.ts[self.i.min(self.ts.len())..]
    }
    fn skip_all(&mut self) {
        if let Some(t) = self.ts.last() {
            self.last = t.span.clone();
        }
        self.i = self.ts.len();
    }
}

fn site(source: SourceId, span: &Span) -> DeclSite {
    DeclSite {
        source: Some(source),
        span: span.clone(),
    }
}

impl Lower {
    fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }
    fn err(&mut self, code: Code, msg: impl Into<String>, span: Span, label: impl Into<String>) {
        let d = Diagnostic::new(code, msg).at(self.source, span, label);
        self.push(d);
    }
    fn use_(&mut self, kind: UseKind, name: &str, span: &Span) {
        self.m.uses.push(Use {
            kind,
            name: name.to_string(),
            span: span.clone(),
        });
    }

    /// "expected X": at the next term if there is one, else after the last one read.
    fn expected(&mut self, cur: &Cur, what: &str) {
        cur.failed.set(true);
        match cur.peek() {
            Some(t) => {
                let msg = format!("expected {what}, found {}", t.describe());
                self.err(
                    Code::NsvMalformed,
                    msg,
                    t.span.clone(),
                    format!("expected {what}"),
                );
            }
            None => {
                let msg = format!("expected {what}");
                self.err(
                    Code::NsvMalformed,
                    msg,
                    cur.last.clone(),
                    format!("expected {what} after this"),
                );
            }
        }
    }
    fn expect_ident<'t>(&mut self, cur: &mut Cur<'t>, what: &str) -> Option<(&'t str, Span)> {
        match cur.peek().and_then(Term::ident) {
            Some(name) => {
                let t = cur.next().expect("peeked");
                Some((name, t.span.clone()))
            }
            None => {
                self.expected(cur, what);
                None
            }
        }
    }
    fn expect_punct(&mut self, cur: &mut Cur, p: Punct, what: &str) -> bool {
        if cur.eat(p) {
            true
        } else {
            self.expected(cur, what);
            false
        }
    }
    /// Report terms left over at the end of a statement.
    fn expect_end(&mut self, cur: &Cur, after: &str) {
        if cur.failed.get() {
            return;
        }
        if let Some(rest) = span_of(cur.rest()) {
            let first = cur.peek().expect("non-empty").describe();
            self.err(
                Code::NsvMalformed,
                format!("expected the end of the statement after {after}, found {first}"),
                rest,
                "not part of the statement",
            );
        }
    }
    fn no_block(&mut self, s: &Statement) {
        if let Some(b) = &s.block {
            let sp = b.span.start..(b.span.start + 1);
            self.err(
                Code::NsvMalformed,
                format!("`{}` takes no block", s.head.name),
                sp,
                "this block is not expected here",
            );
        }
    }
    fn unknown_keyword(&mut self, s: &Statement, allowed: &[&str], context: &str) {
        let name = &s.head.name;
        let sugg = did_you_mean(name, allowed.iter().copied());
        let d = Diagnostic::new(
            Code::NsvUnknownKeyword,
            format!("unknown statement `{name}` {context}"),
        )
        .at(self.source, s.head.span.clone(), "not a keyword here")
        .with_note(format!("expected one of: {}", allowed.join(", ")));
        let d = with_suggestion(d, self.source, s.head.span.clone(), sugg);
        self.push(d);
    }
    fn duplicate(&mut self, what: &str, name: &str, span: &Span, first: &Span) {
        let d = Diagnostic::new(
            Code::NsvDuplicate,
            format!("{what} `{name}` is declared twice"),
        )
        .at(self.source, span.clone(), "declared again here")
        .with_label(self.source, first.clone(), "first declared here");
        self.push(d);
    }

    // ---- top level ----------------------------------------------------------------------

    fn top(&mut self, s: &Statement, pending_plans: &mut Vec<(String, Span)>) {
        match s.head.name.as_str() {
            "type" => self.type_decl(s),
            "predicate" => self.predicate(s),
            "primitive" => self.primitive(s),
            "category" => self.category(s),
            "verb" | "relation" | "particle" | "word" => self.word_class(s),
            "filler" => self.filler(s),
            "frame" => self.frame(s),
            "scene" => self.scene(s),
            "plan" => self.plan(s),
            "test" => self.test(s, pending_plans),
            _ => self.unknown_keyword(s, TOP_KEYWORDS, "at the top level of a file"),
        }
    }

    fn type_decl(&mut self, s: &Statement) {
        self.no_block(s);
        let mut cur = Cur::new(s);
        let Some((name, span)) = self.expect_ident(&mut cur, "the type's name") else {
            return;
        };
        let mut supertypes = Vec::new();
        if cur.eat(Punct::Colon) {
            for (n, sp) in self.name_list(&mut cur, "a supertype") {
                self.use_(UseKind::Type, &n, &sp);
                supertypes.push(n);
            }
        }
        self.expect_end(&cur, "the type declaration");
        if let Some(prev) = self.m.types.iter().find(|t| t.name == name) {
            let first = prev.site.span.clone();
            self.duplicate("type", name, &span, &first);
            return;
        }
        self.m.types.push(TypeDecl {
            name: name.to_string(),
            supertypes,
            doc: s.doc(),
            site: site(self.source, &span),
        });
    }

    /// `a, b, c` (at least one name) up to the end of the terms.
    fn name_list(&mut self, cur: &mut Cur, what: &str) -> Vec<(String, Span)> {
        let mut out = Vec::new();
        loop {
            match self.expect_ident(cur, what) {
                Some((n, sp)) => out.push((n.to_string(), sp)),
                None => {
                    cur.skip_all();
                    break;
                }
            }
            if cur.at_end() {
                break;
            }
            if !self.expect_punct(cur, Punct::Comma, "`,`") {
                cur.skip_all();
                break;
            }
        }
        out
    }

    /// `"a", "b"` (at least one string). Identifiers get a fix that quotes them.
    fn string_list(&mut self, cur: &mut Cur, what: &str) -> Vec<String> {
        let mut out = Vec::new();
        loop {
            match cur.peek() {
                Some(t) if t.string().is_some() => {
                    out.push(t.string().expect("checked").to_string());
                    cur.next();
                }
                Some(t) if t.ident().is_some() => {
                    let word = t.ident().expect("checked");
                    let d = Diagnostic::new(
                        Code::NsvMalformed,
                        format!("expected {what} in quotes, found `{word}`"),
                    )
                    .at(self.source, t.span.clone(), "phrases are strings")
                    .with_fix(
                        self.source,
                        t.span.clone(),
                        escape(word),
                        "quote it",
                    );
                    self.push(d);
                    out.push(word.to_string());
                    cur.next();
                }
                _ => {
                    self.expected(cur, what);
                    cur.skip_all();
                    break;
                }
            }
            if cur.at_end() {
                break;
            }
            if !self.expect_punct(cur, Punct::Comma, "`,`") {
                cur.skip_all();
                break;
            }
        }
        out
    }

    fn predicate(&mut self, s: &Statement) {
        self.no_block(s);
        let mut cur = Cur::new(s);
        let Some(t) = cur.next() else {
            self.expected(&cur, "`Name(Type, ...)`");
            return;
        };
        let TermKind::Call { name, args, .. } = &t.kind else {
            let msg = format!("expected `Name(Type, ...)`, found {}", t.describe());
            self.err(
                Code::NsvMalformed,
                msg,
                t.span.clone(),
                "a predicate is declared like `On(Thing, Thing)`",
            );
            return;
        };
        let mut params = Vec::new();
        let mut keywords = Vec::new();
        for item in split_commas(args) {
            match item {
                [Term {
                    kind: TermKind::Ident(ty),
                    span,
                }] => {
                    self.use_(UseKind::Type, ty, span);
                    params.push(ty.clone());
                    keywords.push(None);
                }
                [Term {
                    kind:
                        TermKind::Call {
                            name: k,
                            args: words,
                            ..
                        },
                    ..
                }] if k.name == "keyword" => {
                    let mut c = Cur::over(words, k.span.clone());
                    let ws = self.name_list(&mut c, "a keyword");
                    params.push("keyword".to_string());
                    keywords.push(Some(ws.into_iter().map(|(w, _)| w).collect()));
                }
                _ => {
                    let span = span_of(item).unwrap_or(t.span.clone());
                    self.err(
                        Code::NsvMalformed,
                        "expected a type or `keyword(word, ...)`",
                        span,
                        "a predicate parameter is a type name",
                    );
                }
            }
        }
        self.expect_end(&cur, "the predicate declaration");
        if let Some(prev) = self.m.predicates.iter().find(|p| p.name == name.name) {
            let first = prev.site.span.clone();
            self.duplicate("predicate", &name.name, &name.span, &first);
            return;
        }
        self.m.predicates.push(PredicateDecl {
            name: name.name.clone(),
            params,
            keywords,
            doc: s.doc(),
            site: site(self.source, &name.span),
        });
    }

    // ---- primitives -----------------------------------------------------------------------

    fn primitive(&mut self, s: &Statement) {
        let mut cur = Cur::new(s);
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
            let mut c = Cur::over(item, anchor);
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
                    let mut wc = Cur::over(words, k.span.clone());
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
                    let mut cur = Cur::new(c);
                    for item in split_commas(&c.terms) {
                        let mut ic = Cur::over(item, cur.last.clone());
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

    fn alias(
        &mut self,
        c: &Statement,
        prim: &mut Primitive,
        param_spans: &[Span],
        seen: &mut BTreeMap<String, Span>,
    ) {
        self.no_block(c);
        let mut cur = Cur::new(c);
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

    /// `pre LITERAL [when PARAM: TYPE] [hint "text"]`.
    fn condition(&mut self, c: &Statement, prim: &Primitive) -> Option<Condition> {
        let mut cur = Cur::new(c);
        let literal = self.literal(&mut cur, prim);
        let mut when = None;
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
                    "`when PARAM: TYPE`, `hint \"text\"` or `repair OP(args)`",
                );
                break;
            }
        }
        Some(Condition {
            literal: literal?,
            when,
            hint,
            repair,
        })
    }

    /// `repair OP(param, ...)`: the step the checker may insert to make a precondition hold.
    fn repair_call(&mut self, cur: &mut Cur, prim: &Primitive) -> Option<RepairCall> {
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
    fn literal(&mut self, cur: &mut Cur, prim: &Primitive) -> Option<Literal> {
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
    fn check_arity(&mut self, pred: &str, arity: usize, span: &Span) {
        self.use_(UseKind::Predicate { arity }, pred, span);
        if let Some(p) = self.m.predicates.iter().find(|p| p.name == pred) {
            if p.params.len() != arity {
                let expected = p.params.len();
                let d = arity_error(self.source, pred, expected, arity, span.clone(), &p.params)
                    .with_label(self.source, p.site.span.clone(), "declared here");
                self.push(d);
            }
        }
    }

    // ---- categories -----------------------------------------------------------------------

    fn category(&mut self, s: &Statement) {
        let mut cur = Cur::new(s);
        let Some((name, span)) = self.expect_ident(&mut cur, "the category's name") else {
            return;
        };
        let mut types = Vec::new();
        if self.expect_punct(&mut cur, Punct::Colon, "`:` and the category's types") {
            for (n, sp) in self.name_list(&mut cur, "a type") {
                self.use_(UseKind::Type, &n, &sp);
                types.push(n);
            }
        }
        self.expect_end(&cur, "the category's types");
        let kind = if types.iter().any(|t| t == "Fixture") {
            CategoryKind::Fixture
        } else {
            CategoryKind::Object
        };
        let mut cat = Category {
            name: name.to_string(),
            kind,
            types,
            nouns: Vec::new(),
            attrs: Vec::new(),
            regions: Vec::new(),
            doc: s.doc(),
            site: site(self.source, &span),
        };
        for c in s.children() {
            match c.head.name.as_str() {
                "noun" => {
                    self.no_block(c);
                    let mut cur = Cur::new(c);
                    let ns = self.string_list(&mut cur, "a noun phrase");
                    cat.nouns.extend(ns);
                }
                "attr" => {
                    self.no_block(c);
                    let a = self.attrs(c);
                    cat.attrs.extend(a);
                }
                "region" => {
                    if let Some(r) = self.category_region(c) {
                        if let Some(prev) = cat.regions.iter().find(|p| p.name == r.name) {
                            let first = prev.site.span.clone();
                            self.duplicate("region", &r.name, &r.site.span, &first);
                        } else {
                            cat.regions.push(r);
                        }
                    }
                }
                _ => self.unknown_keyword(c, CATEGORY_KEYWORDS, "in a category"),
            }
        }
        if let Some(prev) = self.m.categories.iter().find(|c| c.name == cat.name) {
            let first = prev.site.span.clone();
            self.duplicate("category", name, &span, &first);
            return;
        }
        self.m.categories.push(cat);
    }

    /// `attr white, "light blue"`: names or strings.
    fn attrs(&mut self, c: &Statement) -> Vec<String> {
        let mut out = Vec::new();
        let mut cur = Cur::new(c);
        loop {
            match cur.peek() {
                Some(t) if t.ident().is_some() || t.string().is_some() => {
                    out.push(t.ident().or(t.string()).expect("checked").to_string());
                    cur.next();
                }
                _ => {
                    self.expected(&cur, "an attribute");
                    break;
                }
            }
            if cur.at_end() {
                break;
            }
            if !self.expect_punct(&mut cur, Punct::Comma, "`,`") {
                break;
            }
        }
        out
    }

    fn category_region(&mut self, s: &Statement) -> Option<RegionDecl> {
        let mut cur = Cur::new(s);
        let (name, span) = self.expect_ident(&mut cur, "the region's name")?;
        let mut types = Vec::new();
        if self.expect_punct(&mut cur, Punct::Colon, "`:` and the region's types") {
            for (n, sp) in self.name_list(&mut cur, "a type") {
                self.use_(UseKind::Type, &n, &sp);
                types.push(n);
            }
        }
        self.expect_end(&cur, "the region's types");
        let mut r = RegionDecl {
            name: name.to_string(),
            types,
            nouns: Vec::new(),
            attrs: Vec::new(),
            joint: None,
            default_for: Vec::new(),
            relations: Vec::new(),
            site: site(self.source, &span),
        };
        for c in s.children() {
            match c.head.name.as_str() {
                "noun" => {
                    self.no_block(c);
                    let mut cur = Cur::new(c);
                    let ns = self.string_list(&mut cur, "a noun phrase");
                    r.nouns.extend(ns);
                }
                "attr" => {
                    self.no_block(c);
                    let a = self.attrs(c);
                    r.attrs.extend(a);
                }
                "joint" => {
                    self.no_block(c);
                    let mut cur = Cur::new(c);
                    if let Some((j, jsp)) = self.expect_ident(&mut cur, "the joint's name") {
                        if r.joint.is_some() {
                            self.err(
                                Code::NsvMalformed,
                                "a region rides on one joint",
                                jsp,
                                "second `joint`",
                            );
                        } else {
                            r.joint = Some(j.to_string());
                        }
                    }
                    self.expect_end(&cur, "the joint's name");
                }
                "default" => {
                    self.no_block(c);
                    let mut cur = Cur::new(c);
                    for (t, tsp) in self.name_list(&mut cur, "a type") {
                        self.use_(UseKind::Type, &t, &tsp);
                        if !r.types.contains(&t) {
                            let msg = format!(
                                "`default {t}`: the region `{}` does not have type `{t}`",
                                r.name
                            );
                            let d = Diagnostic::new(Code::NsvMalformed, msg)
                                .at(self.source, tsp, "not one of the region's types")
                                .with_help(format!(
                                    "the region's types are: {}",
                                    r.types.join(", ")
                                ));
                            self.push(d);
                        } else if !r.default_for.contains(&t) {
                            r.default_for.push(t);
                        }
                    }
                }
                "relation" => {
                    self.no_block(c);
                    let mut cur = Cur::new(c);
                    for (rel, _) in self.name_list(&mut cur, "a relation class") {
                        if !r.relations.contains(&rel) {
                            r.relations.push(rel);
                        }
                    }
                }
                _ => self.unknown_keyword(c, REGION_KEYWORDS, "in a region"),
            }
        }
        Some(r)
    }

    // ---- lexicon --------------------------------------------------------------------------

    fn word_class(&mut self, s: &Statement) {
        self.no_block(s);
        let mut cur = Cur::new(s);
        let Some((class, span)) = self.expect_ident(&mut cur, "the word class") else {
            return;
        };
        if !self.expect_punct(&mut cur, Punct::Eq, "`=` and the phrases of the class") {
            return;
        }
        let phrases = self.string_list(&mut cur, "a phrase");
        let list = match s.head.name.as_str() {
            "verb" => &mut self.m.lexicon.verbs,
            "relation" => &mut self.m.lexicon.relations,
            "particle" => &mut self.m.lexicon.particles,
            _ => &mut self.m.lexicon.words,
        };
        if let Some(prev) = list.iter().find(|w| w.class == class) {
            let first = prev.site.span.clone();
            let what = format!("{} class", s.head.name);
            self.duplicate(&what, class, &span, &first);
            return;
        }
        list.push(WordClass {
            class: class.to_string(),
            phrases,
            site: site(self.source, &span),
        });
    }

    fn filler(&mut self, s: &Statement) {
        self.no_block(s);
        let mut cur = Cur::new(s);
        for p in self.string_list(&mut cur, "a filler phrase") {
            if !self.m.lexicon.fillers.contains(&p) {
                self.m.lexicon.fillers.push(p);
            }
        }
    }

    fn frame(&mut self, s: &Statement) {
        self.no_block(s);
        let mut cur = Cur::new(s);
        let Some((op, op_span)) = self.expect_ident(&mut cur, "the primitive the frame selects")
        else {
            return;
        };
        if !self.expect_punct(
            &mut cur,
            Punct::Eq,
            "`=`, the verb class and the frame's items",
        ) {
            return;
        }
        let Some((verb, verb_span)) = self.expect_ident(&mut cur, "a verb class") else {
            return;
        };
        self.use_(UseKind::Primitive, op, &op_span);
        self.use_(UseKind::VerbClass, verb, &verb_span);
        let mut items = Vec::new();
        while let Some(t) = cur.peek() {
            match t.ident() {
                Some(item) => {
                    self.use_(UseKind::FrameItem { op: op.to_string() }, item, &t.span);
                    items.push((item.to_string(), t.span.clone()));
                    cur.next();
                }
                None => {
                    self.expected(&cur, "a parameter or a word class");
                    break;
                }
            }
        }
        let decl = FrameDecl {
            op: op.to_string(),
            op_span: op_span.clone(),
            verb: verb.to_string(),
            verb_span,
            items,
            site: site(self.source, &op_span),
        };
        if let Some(prev) = self.m.frames.iter().find(|f| same_frame(f, &decl)) {
            let first = prev.site.span.clone();
            self.duplicate("frame", op, &op_span, &first);
            return;
        }
        self.m.frames.push(decl);
    }

    // ---- scenes ---------------------------------------------------------------------------

    fn scene(&mut self, s: &Statement) {
        let mut cur = Cur::new(s);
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

    fn scene_ids(&self) -> Vec<String> {
        let mut ids: Vec<String> = self.m.scenes.iter().map(|sc| sc.id.clone()).collect();
        ids.extend(self.m.imports.iter().map(SceneImport::id));
        ids
    }

    fn scene_first_site(&self, id: &str) -> Option<Span> {
        if let Some(i) = self.m.scenes.iter().position(|sc| sc.id == id) {
            return Some(self.scene_name_spans.get(i).cloned().unwrap_or_default());
        }
        self.m
            .imports
            .iter()
            .find(|i| i.id() == id)
            .map(|i| i.name_span.clone().unwrap_or(i.path_span.clone()))
    }

    fn import(&mut self, name: Option<(String, Span)>, path: &str, path_span: Span, s: &Statement) {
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
}

impl Lower {
    fn inline_scene(&mut self, s: &Statement, name: &str, nspan: Span) {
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
                "fixture" | "object" => {
                    self.no_block(c);
                    let mut cur = Cur::new(c);
                    let Some((n, nsp)) = self.expect_ident(&mut cur, "the entity's name") else {
                        continue;
                    };
                    // A malformed entity still declares its name (no cascades of E0812).
                    malformed.insert(n.to_string());
                    if !self.expect_punct(&mut cur, Punct::Colon, "`:` and the entity's category") {
                        continue;
                    }
                    let Some((cat, csp)) = self.expect_ident(&mut cur, "a category") else {
                        continue;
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
                        continue;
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
                "language" | "problem" => {
                    self.no_block(c);
                    let mut cur = Cur::new(c);
                    let Some(t) = cur.peek().filter(|t| t.string().is_some()) else {
                        self.expected(&cur, "a string");
                        continue;
                    };
                    cur.next();
                    self.expect_end(&cur, "the string");
                    let text = t.string().expect("checked").to_string();
                    if c.head.name == "language" {
                        if let Some(first) = &language_span {
                            let first = first.clone();
                            self.duplicate("scene language", "language", &c.head.span, &first);
                            continue;
                        }
                        language_span = Some(c.head.span.clone());
                        sc.language = Some(text);
                        sc.language_span = Some(t.span.clone());
                    } else {
                        sc.problem = Some(text);
                    }
                }
                "interest" => {
                    self.no_block(c);
                    let mut cur = Cur::new(c);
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

    fn unknown_scene_name(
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
    fn scene_region(
        &mut self,
        c: &Statement,
        sc: &Scene,
        malformed: &BTreeSet<String>,
    ) -> Option<Region> {
        self.no_block(c);
        let mut cur = Cur::new(c);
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
    fn more_ranges(&mut self, cur: &mut Cur, region: &mut Region) -> bool {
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
    fn numbers<const N: usize>(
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
    fn scene_atoms(
        &mut self,
        c: &Statement,
        names: &BTreeMap<String, Span>,
        scene_index: usize,
        scene_name: &str,
    ) -> Vec<(Atom, Span)> {
        let mut out = Vec::new();
        let cur = Cur::new(c);
        if c.terms.is_empty() {
            self.expected(&cur, "an atom such as `On(a, b)`");
        }
        for item in split_commas(&c.terms) {
            let anchor = span_of(item).unwrap_or(c.head.span.clone());
            let mut ic = Cur::over(item, anchor.clone());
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
    fn atom(&mut self, cur: &mut Cur) -> Option<(Atom, Vec<Span>, Span)> {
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

    // ---- plans ----------------------------------------------------------------------------

    fn plan(&mut self, s: &Statement) {
        let mut cur = Cur::new(s);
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

    fn steps(&mut self, stmts: &[Statement]) -> Vec<PlanStep> {
        let mut out = Vec::new();
        for c in stmts {
            self.no_block(c);
            self.use_(UseKind::Primitive, &c.head.name, &c.head.span);
            let mut args = Vec::new();
            let mut cur = Cur::new(c);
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
            out.push(PlanStep {
                op: c.head.name.clone(),
                op_span: c.head.span.clone(),
                args,
                span: c.span.clone(),
            });
        }
        out
    }

    // ---- tests ----------------------------------------------------------------------------

    fn test(&mut self, s: &Statement, pending_plans: &mut Vec<(String, Span)>) {
        let mut cur = Cur::new(s);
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
                    self.no_block(c);
                    let mut cur = Cur::new(c);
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
                    self.no_block(c);
                    let mut cur = Cur::new(c);
                    if let Some((sn, ssp)) =
                        self.expect_ident(&mut cur, "the name of a scene declared above")
                    {
                        match self.find_scene(sn) {
                            Some(r) => {
                                self.use_(UseKind::Scene, sn, &ssp);
                                test.scene = Some(r);
                            }
                            None => {
                                let ids = self.scene_ids();
                                let sugg = did_you_mean(sn, ids.iter().map(String::as_str));
                                let d = Diagnostic::new(
                                    Code::NsvUnknownScene,
                                    format!("no scene `{sn}` is declared above"),
                                )
                                .at(
                                    self.source,
                                    ssp.clone(),
                                    "unknown scene",
                                );
                                let d = with_suggestion(d, self.source, ssp, sugg);
                                self.push(d);
                            }
                        }
                    }
                    self.expect_end(&cur, "the scene's name");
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

    fn find_scene(&self, id: &str) -> Option<SceneRef> {
        if let Some(i) = self.m.scenes.iter().position(|s| s.id == id) {
            return Some(SceneRef::Inline(i));
        }
        self.m
            .imports
            .iter()
            .position(|i| i.id() == id)
            .map(SceneRef::Import)
    }

    fn expect(&mut self, c: &Statement, pending_plans: &mut Vec<(String, Span)>) -> Option<Expect> {
        let mut cur = Cur::new(c);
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
                    let mut ic = Cur::over(item, anchor);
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
    fn code(&mut self, cur: &mut Cur) -> Option<(Code, Span)> {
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

fn same_frame(a: &FrameDecl, b: &FrameDecl) -> bool {
    a.op == b.op
        && a.verb == b.verb
        && a.items.len() == b.items.len()
        && a.items.iter().zip(&b.items).all(|(x, y)| x.0 == y.0)
}

fn arity_error(
    source: SourceId,
    pred: &str,
    expected: usize,
    got: usize,
    span: Span,
    params: &[String],
) -> Diagnostic {
    let plural = |n: usize| if n == 1 { "argument" } else { "arguments" };
    Diagnostic::new(
        Code::NsvArity,
        format!(
            "`{pred}` takes {expected} {}, but {got} {} given",
            plural(expected),
            if got == 1 { "is" } else { "are" }
        ),
    )
    .at(source, span, format!("given {got} {}", plural(got)))
    .with_note(format!("`{pred}({})`", params.join(", ")))
}

// ---- checks against a vocabulary ------------------------------------------------------------

/// Names visible to a module: its own declarations first, then the base vocabulary's.
struct Env<'a> {
    m: &'a Module,
    v: &'a Vocabulary,
}

impl<'a> Env<'a> {
    fn types(&self) -> Vec<&'a str> {
        dedup(
            self.m
                .types
                .iter()
                .map(|t| t.name.as_str())
                .chain(self.v.types.iter().map(|t| t.name.as_str())),
        )
    }
    fn predicate(&self, n: &str) -> Option<&'a PredicateDecl> {
        self.m
            .predicates
            .iter()
            .chain(self.v.predicates.iter())
            .find(|p| p.name == n)
    }
    fn predicates(&self) -> Vec<&'a str> {
        dedup(
            self.m
                .predicates
                .iter()
                .chain(self.v.predicates.iter())
                .map(|p| p.name.as_str()),
        )
    }
    fn primitive(&self, n: &str) -> Option<&'a Primitive> {
        self.m
            .primitives
            .iter()
            .chain(self.v.primitives.iter())
            .find(|p| p.name == n)
    }
    fn primitives(&self) -> Vec<&'a str> {
        dedup(
            self.m
                .primitives
                .iter()
                .chain(self.v.primitives.iter())
                .map(|p| p.name.as_str()),
        )
    }
    fn category(&self, n: &str) -> Option<&'a Category> {
        self.m
            .categories
            .iter()
            .chain(self.v.categories.iter())
            .find(|c| c.name == n)
    }
    fn categories(&self, kind: CategoryKind) -> Vec<&'a str> {
        dedup(
            self.m
                .categories
                .iter()
                .chain(self.v.categories.iter())
                .filter(|c| c.kind == kind)
                .map(|c| c.name.as_str()),
        )
    }
    fn verb_classes(&self) -> Vec<&'a str> {
        dedup(
            self.m
                .lexicon
                .verbs
                .iter()
                .chain(self.v.lexicon.verbs.iter())
                .map(|w| w.class.as_str()),
        )
    }
    /// Classes a frame may require: relations, particles and other word classes.
    fn word_classes(&self) -> Vec<&'a str> {
        let l = [&self.m.lexicon, &self.v.lexicon];
        dedup(
            l.iter()
                .flat_map(|x| {
                    x.relations
                        .iter()
                        .chain(x.particles.iter())
                        .chain(x.words.iter())
                })
                .map(|w| w.class.as_str()),
        )
    }
}

fn dedup<'a>(it: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut seen = BTreeSet::new();
    it.filter(|x| seen.insert(*x)).collect()
}

/// Check a module's references and plan steps against `vocab` plus the module itself.
/// `vocab` may or may not already contain the module (a vocabulary extended with it).
pub fn check_against(m: &Module, vocab: &Vocabulary) -> Vec<Diagnostic> {
    let env = Env { m, v: vocab };
    let src = m.source;
    let mut out = Vec::new();
    let unknown = |code: Code, what: &str, name: &str, span: &Span, cands: Vec<&str>| {
        let sugg = did_you_mean(name, cands.iter().copied());
        let d = Diagnostic::new(code, format!("unknown {what} `{name}`")).at(
            src,
            span.clone(),
            format!("not a declared {what}"),
        );
        with_suggestion(d, src, span.clone(), sugg)
    };
    for u in &m.uses {
        match &u.kind {
            UseKind::Type => {
                if !env.types().contains(&u.name.as_str()) {
                    out.push(unknown(
                        Code::NsvUnknownType,
                        "type",
                        &u.name,
                        &u.span,
                        env.types(),
                    ));
                }
            }
            UseKind::Predicate { arity } => {
                if m.predicates.iter().any(|p| p.name == u.name) {
                    continue; // checked by `lower`
                }
                match env.predicate(&u.name) {
                    None => out.push(unknown(
                        Code::NsvUnknownPredicate,
                        "predicate",
                        &u.name,
                        &u.span,
                        env.predicates(),
                    )),
                    Some(p) if p.params.len() != *arity => {
                        let mut d = arity_error(
                            src,
                            &u.name,
                            p.params.len(),
                            *arity,
                            u.span.clone(),
                            &p.params,
                        );
                        if let Some(s) = p.site.source {
                            d = d.with_label(s, p.site.span.clone(), "declared here");
                        }
                        out.push(d);
                    }
                    Some(_) => {}
                }
            }
            UseKind::Primitive => {
                if env.primitive(&u.name).is_none() {
                    out.push(unknown(
                        Code::NsvUnknownPrimitive,
                        "primitive",
                        &u.name,
                        &u.span,
                        env.primitives(),
                    ));
                }
            }
            UseKind::Category { kind } => match env.category(&u.name) {
                None => out.push(unknown(
                    Code::NsvUnknownCategory,
                    "category",
                    &u.name,
                    &u.span,
                    env.categories(*kind),
                )),
                Some(c) if c.kind != *kind => {
                    let (decl, is) = match kind {
                        CategoryKind::Fixture => ("a fixture", "an object category"),
                        CategoryKind::Object => {
                            ("an object", "a fixture category (it has type `Fixture`)")
                        }
                    };
                    let mut d =
                        Diagnostic::new(Code::NsvCategoryKind, format!("`{}` is {is}", u.name))
                            .at(src, u.span.clone(), format!("declared as {decl}"))
                            .with_help(match kind {
                                CategoryKind::Fixture => "declare it with `object`",
                                CategoryKind::Object => "declare it with `fixture`",
                            });
                    if let Some(s) = c.site.source {
                        d = d.with_label(s, c.site.span.clone(), "category declared here");
                    }
                    out.push(d);
                }
                Some(_) => {}
            },
            UseKind::VerbClass => {
                if !env.verb_classes().contains(&u.name.as_str()) {
                    out.push(unknown(
                        Code::NsvUnknownWordClass,
                        "verb class",
                        &u.name,
                        &u.span,
                        env.verb_classes(),
                    ));
                }
            }
            UseKind::FrameItem { op } => {
                let Some(p) = env.primitive(op) else { continue };
                if p.param(&u.name).is_some() || env.word_classes().contains(&u.name.as_str()) {
                    continue;
                }
                let mut cands: Vec<&str> = p.params.iter().map(|q| q.name.as_str()).collect();
                cands.extend(env.word_classes());
                let sugg = did_you_mean(&u.name, cands);
                let d = Diagnostic::new(
                    Code::NsvFrameItem,
                    format!(
                        "`{}` is neither a parameter of `{op}` nor a word class",
                        u.name
                    ),
                )
                .at(src, u.span.clone(), "unknown frame item")
                .with_note(format!(
                    "the parameters of `{op}` are: {}",
                    p.params
                        .iter()
                        .map(|q| q.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
                out.push(with_suggestion(d, src, u.span.clone(), sugg));
            }
            UseKind::SceneName { .. } | UseKind::Scene | UseKind::Plan => {}
            UseKind::AtomArg { pred, index, scene } => {
                let is_kw = env
                    .predicate(pred)
                    .and_then(|p| p.keywords.get(*index).cloned().flatten())
                    .is_some_and(|ws| ws.contains(&u.name));
                if is_kw {
                    continue;
                }
                let Some(sc) = m.scenes.get(*scene) else {
                    continue;
                };
                let names: Vec<&str> = sc
                    .entities()
                    .map(|e| e.name.as_str())
                    .chain(sc.regions.iter().map(|r| r.name.as_str()))
                    .collect();
                let sugg = did_you_mean(&u.name, names);
                let d = Diagnostic::new(
                    Code::NsvUnknownSceneName,
                    format!("scene `{}` has no entity or region `{}`", sc.id, u.name),
                )
                .at(src, u.span.clone(), "not declared in the scene");
                out.push(with_suggestion(d, src, u.span.clone(), sugg));
            }
        }
    }
    let steps = m.plans.iter().flat_map(|p| p.steps.iter()).chain(
        m.tests
            .iter()
            .flat_map(|t| t.expects.iter())
            .flat_map(|e| match &e.kind {
                ExpectKind::Steps(s) => s.as_slice(),
                _ => &[],
            }),
    );
    for step in steps {
        if let Some(p) = env.primitive(&step.op) {
            check_step(src, step, p, &mut out);
        }
    }
    out
}

/// Arguments of a plan step against its primitive's parameters.
fn check_step(src: SourceId, step: &PlanStep, p: &Primitive, out: &mut Vec<Diagnostic>) {
    let mut bound: Vec<Option<&PlanArg>> = vec![None; p.params.len()];
    let mut positional = 0;
    let mut unknown_param = false;
    for a in &step.args {
        let idx = match &a.param {
            None => {
                let i = positional;
                positional += 1;
                if i >= p.params.len() {
                    let n = p.params.len();
                    let d = Diagnostic::new(
                        Code::NsvArity,
                        format!(
                            "`{}` takes {n} {}, but more are given",
                            p.name,
                            if n == 1 { "argument" } else { "arguments" }
                        ),
                    )
                    .at(src, a.value_span.clone(), "one argument too many")
                    .with_note(signature(p));
                    out.push(d);
                    continue;
                }
                i
            }
            Some((name, nsp)) => match p
                .params
                .iter()
                .position(|q| &q.name == name || q.aliases.contains(name))
            {
                Some(i) => i,
                None => {
                    let sugg = did_you_mean(name, p.params.iter().map(|q| q.name.as_str()));
                    let d = Diagnostic::new(
                        Code::NsvUnknownParam,
                        format!("`{}` has no parameter `{name}`", p.name),
                    )
                    .at(src, nsp.clone(), "not a parameter")
                    .with_note(signature(p));
                    out.push(with_suggestion(d, src, nsp.clone(), sugg));
                    unknown_param = true;
                    continue;
                }
            },
        };
        if let Some(prev) = bound[idx] {
            let d = Diagnostic::new(
                Code::NsvDuplicate,
                format!("parameter `{}` is given twice", p.params[idx].name),
            )
            .at(src, a.value_span.clone(), "given again here")
            .with_label(src, prev.value_span.clone(), "first given here");
            out.push(d);
            continue;
        }
        bound[idx] = Some(a);
        if let Some(words) = &p.params[idx].keyword {
            if !words.contains(&a.value) {
                let sugg = did_you_mean(&a.value, words.iter().map(String::as_str));
                let d = Diagnostic::new(
                    Code::NsvBadKeyword,
                    format!(
                        "`{}` is not a valid `{}` of `{}`",
                        a.value, p.params[idx].name, p.name
                    ),
                )
                .at(src, a.value_span.clone(), "not one of the keywords")
                .with_note(format!("expected one of: {}", words.join(", ")));
                out.push(with_suggestion(d, src, a.value_span.clone(), sugg));
            }
        }
    }
    let missing: Vec<&str> = p
        .params
        .iter()
        .zip(&bound)
        .filter(|(_, b)| b.is_none())
        .map(|(q, _)| q.name.as_str())
        .collect();
    if !missing.is_empty() && !unknown_param {
        let list = missing
            .iter()
            .map(|m| format!("`{m}`"))
            .collect::<Vec<_>>()
            .join(", ");
        let d = Diagnostic::new(
            Code::NsvArity,
            format!(
                "step `{}` is missing {} {list}",
                p.name,
                if missing.len() == 1 {
                    "argument"
                } else {
                    "arguments"
                }
            ),
        )
        .at(src, step.op_span.clone(), "incomplete step")
        .with_note(signature(p));
        out.push(d);
    }
}

fn signature(p: &Primitive) -> String {
    let params: Vec<String> = p
        .params
        .iter()
        .map(|q| match &q.keyword {
            Some(ws) => format!("{}: keyword({})", q.name, ws.join(", ")),
            None => format!("{}: {}", q.name, q.types.join(" | ")),
        })
        .collect();
    format!("`{}({})`", p.name, params.join(", "))
}

// ---- vocabulary assembly --------------------------------------------------------------------

impl Vocabulary {
    /// Add `module`'s declarations. A name the vocabulary already declares is an error
    /// (`E0802`) and keeps the vocabulary's declaration. Frames are resolved here: an
    /// item that names a parameter (or alias) of the op becomes [`FrameItem::Slot`] with
    /// the parameter's name, any other item a [`FrameItem::Word`] (`check_against`
    /// reports items that are neither).
    pub fn extend(&mut self, module: &Module) -> Vec<Diagnostic> {
        let src = module.source;
        let mut out = Vec::new();
        let dup = |what: &str, name: &str, at: &DeclSite, first: &DeclSite| {
            let mut d = Diagnostic::new(
                Code::NsvDuplicate,
                format!("{what} `{name}` is already declared"),
            )
            .at(
                at.source.unwrap_or(src),
                at.span.clone(),
                "declared again here",
            );
            if let Some(s) = first.source {
                d = d.with_label(s, first.span.clone(), "first declared here");
            }
            d
        };
        for t in &module.types {
            match self.types.iter().find(|x| x.name == t.name) {
                Some(prev) => out.push(dup("type", &t.name, &t.site, &prev.site)),
                None => self.types.push(t.clone()),
            }
        }
        for p in &module.predicates {
            match self.predicates.iter().find(|x| x.name == p.name) {
                Some(prev) => out.push(dup("predicate", &p.name, &p.site, &prev.site)),
                None => self.predicates.push(p.clone()),
            }
        }
        for p in &module.primitives {
            match self.primitives.iter().find(|x| x.name == p.name) {
                Some(prev) => out.push(dup("primitive", &p.name, &p.site, &prev.site)),
                None => self.primitives.push(p.clone()),
            }
        }
        for c in &module.categories {
            match self.categories.iter().find(|x| x.name == c.name) {
                Some(prev) => out.push(dup("category", &c.name, &c.site, &prev.site)),
                None => self.categories.push(c.clone()),
            }
        }
        let lex = &module.lexicon;
        let classes: [(&str, &Vec<WordClass>, &mut Vec<WordClass>); 4] = [
            ("verb class", &lex.verbs, &mut self.lexicon.verbs),
            (
                "relation class",
                &lex.relations,
                &mut self.lexicon.relations,
            ),
            (
                "particle class",
                &lex.particles,
                &mut self.lexicon.particles,
            ),
            ("word class", &lex.words, &mut self.lexicon.words),
        ];
        for (what, new, base) in classes {
            for w in new {
                match base.iter().find(|x| x.class == w.class) {
                    Some(prev) => out.push(dup(what, &w.class, &w.site, &prev.site)),
                    None => base.push(w.clone()),
                }
            }
        }
        for f in &lex.fillers {
            if !self.lexicon.fillers.contains(f) {
                self.lexicon.fillers.push(f.clone());
            }
        }
        for f in &module.frames {
            let prim = self.primitive(&f.op).cloned();
            let pattern: Vec<FrameItem> = f
                .items
                .iter()
                .map(
                    |(item, _)| match prim.as_ref().and_then(|p| p.param(item)) {
                        Some(param) => FrameItem::Slot(param.name.clone()),
                        None => FrameItem::Word(item.clone()),
                    },
                )
                .collect();
            let frame = Frame {
                op: f.op.clone(),
                verb: f.verb.clone(),
                pattern,
                site: f.site.clone(),
            };
            match self
                .lexicon
                .frames
                .iter()
                .find(|x| x.op == frame.op && x.verb == frame.verb && x.pattern == frame.pattern)
            {
                Some(prev) => out.push(dup("frame", &f.op, &f.site, &prev.site)),
                None => self.lexicon.frames.push(frame),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nsv::parse;

    fn lower_ok(text: &str) -> Module {
        let (f, d) = parse(text, SourceId(7));
        assert!(d.is_empty(), "{d:#?}");
        let (m, d) = lower(&f, SourceId(7));
        assert!(d.is_empty(), "{d:#?}");
        m
    }

    const FILE: &str = include_str!("../../tests/nsv/valid_everything.nsv");

    #[test]
    fn vocabulary_declarations() {
        let m = lower_ok(FILE);
        assert_eq!(m.types[0].name, "Wipeable");
        assert_eq!(
            m.types[0].doc.as_deref(),
            Some("Something the cloth can wipe.")
        );
        assert_eq!(&FILE[m.types[0].site.span.clone()], "Wipeable");
        assert_eq!(m.types[0].site.source, Some(SourceId(7)));
        let wipe = &m.primitives[0];
        assert_eq!(wipe.params[1].aliases, ["cloth", "rag"]);
        assert_eq!(wipe.pre.len(), 2);
        assert_eq!(wipe.pre[0].hint.as_deref(), Some("pick up the cloth first"));
        assert_eq!(wipe.pre[1].when, Some(("object".into(), "Openable".into())));
        assert_eq!(
            wipe.effects,
            [Literal {
                negated: false,
                pred: "Clean".into(),
                args: vec![VTerm::Param("object".into())]
            }]
        );
        let counter = &m.categories[1];
        assert_eq!(counter.kind, CategoryKind::Fixture);
        assert_eq!(m.categories[0].kind, CategoryKind::Object);
        assert_eq!(m.categories[0].attrs, ["blue", "light blue"]);
        let drawer = counter.region("drawer").unwrap();
        assert_eq!(drawer.joint.as_deref(), Some("drawer_joint"));
        assert_eq!(drawer.default_for, ["Container"]);
        assert_eq!(m.lexicon.verbs[0].phrases, ["wipe", "clean"]);
        assert_eq!(m.lexicon.fillers, ["please"]);
        assert!(m.lexicon.frames.is_empty());
        assert_eq!(
            m.frames[0]
                .items
                .iter()
                .map(|i| i.0.as_str())
                .collect::<Vec<_>>(),
            ["object", "with", "tool"]
        );
    }

    #[test]
    fn scenes_plans_and_tests() {
        let m = lower_ok(FILE);
        let sc = &m.scenes[0];
        assert_eq!(sc.id, "kitchen");
        assert_eq!(sc.fixtures[0].name, "counter_1");
        assert_eq!(sc.objects[0].category, "cloth");
        let r = sc.region("counter_1_cloth_region").unwrap();
        assert_eq!(
            (r.local.as_str(), r.target.as_str()),
            ("cloth_region", "counter_1")
        );
        assert_eq!(r.ranges, [[0.0, -0.1, 0.1, 0.0], [0.2, 0.2, 0.3, 0.3]]);
        assert_eq!(r.yaw, Some([0.0, 2.5]));
        assert!(sc.region("counter_1_drawer").unwrap().ranges.is_empty());
        assert_eq!(sc.init[1], Atom::new("Open", ["counter_1_drawer"]));
        assert_eq!(sc.goal, [Atom::new("Clean", ["counter_1_drawer"])]);
        assert_eq!(
            sc.language.as_deref(),
            Some("wipe the drawer with the cloth")
        );
        assert_eq!(
            &FILE[sc.language_span.clone().unwrap()],
            "\"wipe the drawer with the cloth\""
        );
        let plan = &m.plans[0];
        assert_eq!(plan.scene, Some(SceneRef::Inline(0)));
        assert_eq!(plan.doc.as_deref(), Some("The whole task by hand."));
        assert_eq!(plan.steps.len(), 3);
        assert_eq!(plan.steps[1].args[1].value, "cloth_1");
        assert_eq!(plan.steps[2].args[1].param.as_ref().unwrap().0, "rag");
        let t = &m.tests[0];
        assert_eq!(t.name, "wiping compiles");
        assert!(
            matches!(&t.action, Some(TestAction::Compile { instruction, .. }) if instruction.starts_with("please"))
        );
        assert!(matches!(&t.expects[0].kind, ExpectKind::Ops(ops) if ops.len() == 2));
        assert!(
            matches!(&t.expects[1].kind, ExpectKind::Goal(g) if g[0].0 == Atom::new("Clean", ["counter_1_drawer"]))
        );
        assert!(
            matches!(&t.expects[2].kind, ExpectKind::Plan { name, .. } if name == "wipe_drawer")
        );
        assert!(matches!(&m.tests[1].expects[0].kind, ExpectKind::Valid));
        assert_eq!(m.tests[1].scene, Some(SceneRef::Inline(0)));
    }

    #[test]
    fn imports_and_scene_in_effect() {
        let m = lower_ok(concat!(
            "plan first {\n  pick a\n}\n",
            "scene \"../libero/x/KITCHEN_SCENE3_turn_on.bddl\"\n",
            "plan second {\n  pick a\n}\n",
            "scene living = \"a/b.bddl\"\n",
            "scene k {\n}\n",
            "test \"t\" {\n  scene KITCHEN_SCENE3_turn_on\n  check second\n  expect error E0701 at \"x\"\n}\n",
            "test \"u\" {\n  compile \"x\"\n  expect plan {\n    pick a\n  }\n}\n",
        ));
        assert_eq!(m.imports[0].id(), "KITCHEN_SCENE3_turn_on");
        assert_eq!(m.imports[1].id(), "living");
        assert_eq!(m.imports[1].path, "a/b.bddl");
        assert_eq!(m.plans[0].scene, None);
        assert_eq!(m.plans[1].scene, Some(SceneRef::Import(0)));
        assert_eq!(m.tests[0].scene, Some(SceneRef::Import(0)));
        assert_eq!(m.tests[1].scene, Some(SceneRef::Inline(0)));
        assert!(matches!(&m.tests[0].expects[0].kind,
            ExpectKind::Error { code: Code::NsvUnclosedDelimiter, at: Some((t, _)), .. } if t == "x"));
        assert!(matches!(&m.tests[1].expects[0].kind, ExpectKind::Steps(s) if s[0].op == "pick"));
    }

    #[test]
    fn extend_resolves_frames_and_rejects_duplicates() {
        let std = crate::stdlib::get();
        let m = lower_ok(FILE);
        let mut v = std.vocab.clone();
        assert!(check_against(&m, &v).is_empty());
        assert!(v.extend(&m).is_empty());
        let f = v.lexicon.frames.iter().find(|f| f.op == "wipe").unwrap();
        assert_eq!(
            f.pattern,
            [
                FrameItem::Slot("object".into()),
                FrameItem::Word("with".into()),
                FrameItem::Slot("tool".into())
            ]
        );
        // Checking against a vocabulary that already holds the module changes nothing.
        assert!(check_against(&m, &v).is_empty());
        let again = v.extend(&m);
        assert!(!again.is_empty() && again.iter().all(|d| d.code == Code::NsvDuplicate));
        let d = &again[0];
        assert_eq!(d.secondary[0].span, m.types[0].site.span);
    }

    #[test]
    fn frame_items_resolve_through_aliases() {
        let std = crate::stdlib::get();
        // Class names stdlib/lexicon.nsv does not use (a second `relation in` would be a duplicate).
        let m = lower_ok("relation inward = \"inward\"\nverb stow = \"stow\"\nframe place_in = stow object inward support\n");
        assert!(check_against(&m, &std.vocab).is_empty());
        let mut v = std.vocab.clone();
        assert!(v.extend(&m).is_empty());
        let f = v.lexicon.frames.last().unwrap();
        assert_eq!(f.pattern[2], FrameItem::Slot("container".into()));
    }
}
