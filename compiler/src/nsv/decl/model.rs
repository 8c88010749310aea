//! What one `.nsv` file declares, as [`lower`](super::lower) returns it: the [`Module`],
//! its plans, tests and scene imports, and every [`Use`] of a vocabulary name (what
//! [`check_against`](super::check_against), hover and go-to-definition read). Plain data:
//! no checks here.

use crate::diag::{Code, SourceId, Span};
use crate::scene::{Atom, Scene};
use crate::vocab::{
    Category, CategoryKind, DeclSite, Knowledge, Lexicon, PredicateDecl, Primitive, TypeDecl,
};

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
    "knowledge",
    "scene",
    "plan",
    "test",
];
/// Head keywords inside `primitive { }`.
pub const PRIMITIVE_KEYWORDS: &[&str] = &["alias", "pre", "eff", "goal"];
/// Head keywords inside `category { }`.
pub const CATEGORY_KEYWORDS: &[&str] = &["noun", "attr", "region", "drives"];
/// Statements of a `knowledge category NAME { ... }` or `knowledge verb CLASS { ... }` block.
pub const KNOWLEDGE_KEYWORDS: &[&str] =
    &["sense", "kind_of", "synonym", "hypernym", "part", "gloss"];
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
    /// `knowledge category|verb NAME { ... }`.
    pub knowledge: Vec<Knowledge>,
    /// Word classes and fillers. `lexicon.frames` stays empty: frames are in
    /// [`Module::frames`] until
    /// [`Vocabulary::extend`](crate::vocab::Vocabulary::extend) resolves them.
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
    /// Every reference to a vocabulary name, in source order (for [`check_against`](super::check_against),
    /// hover and go-to-definition).
    pub uses: Vec<Use>,
}

/// `frame OP = VERBCLASS item...` before resolution.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameDecl {
    pub op: String,
    pub op_span: Span,
    /// Other primitives the frame may select (`frame turn_on | turn_off = press object`):
    /// the checker takes the one the state allows when the step is reached.
    pub alternatives: Vec<String>,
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
    pub steps: Vec<StepDecl>,
    /// The last scene declared above the plan.
    pub scene: Option<SceneRef>,
    pub doc: Option<String>,
    pub site: DeclSite,
    /// The whole statement.
    pub span: Span,
}

/// `place_on porcelain_mug_1 plate_1` or `place_on object: a, support: b`.
#[derive(Clone, Debug, PartialEq)]
pub struct StepDecl {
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
    Steps(Vec<StepDecl>),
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
    /// The verb class of a frame or of a `knowledge verb` statement.
    VerbClass,
    /// The category of a `knowledge category` statement (either kind).
    AnyCategory,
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
