//! The compile driver: runs the phases in order and owns the table of sources.
//!
//! ```text
//! instruction ─ Parser::parse ─ Parser::lower ─ ground::ground ─ check::check ─ ir::emit
//! plan file   ─ ir::external::parse ─ ground::resolve_name ──┘
//! ```
//!
//! Both routes end in the same checker: an external plan (a person's or a VLM's) is checked
//! exactly like a compiled one. Invariants: the driver never panics on any input; a plan is
//! produced only when no phase reported an error; every emitted document validates against
//! the published schema (tested); the session's `Sources` starts as a copy of stdlib's, so
//! labels pointing into stdlib render.

use crate::check::{self, BoundStep, CheckOptions, CheckedPlan, SceneGoal};
use crate::diag::{has_errors, render, Code, Diagnostic, SourceId, Sources};
use crate::ground::{self, GroundStep};
use crate::instr::{self, ast::DraftStep};
use crate::ir::{self, emit, external};
use crate::nsv;
use crate::scene::{bddl, Scene, SceneOrigin};
use crate::semantic::{self, RouteState};
use crate::stdlib;
use crate::vocab::Vocabulary;
use std::borrow::Cow;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};

/// The scene `compile` uses when none is given.
pub const DEFAULT_SCENE: &str = "kitchen";

/// Everything one run of the compiler needs: sources and the vocabulary.
#[derive(Clone)]
pub struct Session {
    pub sources: Sources,
    pub vocab: Vocabulary,
    /// The instruction parser compiled from `vocab.lexicon`; rebuilt when a loaded `.nsv`
    /// file extends the vocabulary.
    parser: Arc<instr::Parser>,
    /// Identifies the vocabulary's contents: 0 for stdlib's, a fresh number after every
    /// extension. A [`PreparedScene`] remembers the one it was built for.
    vocab_id: u64,
    /// Grounding's word classes of `vocab` (colours, position words, generic nouns).
    words: Arc<ground::WordClasses>,
    /// The semantic second route (`crate::semantic`): unset unless the caller sets it.
    route: RouteState,
}

/// Vocabulary identities handed out by [`Session::extend`] (0 is stdlib's).
static NEXT_VOCAB_ID: AtomicU64 = AtomicU64::new(1);

/// A scene made ready for compiling and checking many plans in it: grounding's index of
/// referents and of every name's affordance types, and the checker's initial state, each
/// computed once ([`Session::prepare`]). Every compilation against it does the same work
/// as against the bare scene and gives the same result; the per-scene part is not
/// repeated. Invariant: it belongs to the vocabulary it was built with; a session whose
/// vocabulary has changed since prepares the scene again rather than use it.
pub struct PreparedScene<'s> {
    pub scene: &'s Scene,
    vocab_id: u64,
    index: ground::SceneIndex,
    initial: check::Initial,
    /// `initial.note` rendered for the IR (it has no spans, so no source is needed).
    initial_note_json: Option<serde_json::Value>,
}

impl PreparedScene<'_> {
    /// The affordance types of a scene name (with supertypes), as `ground::types_of`.
    fn types_of(&self, name: &str, vocab: &Vocabulary) -> Cow<'_, [String]> {
        self.index.types_of(name, self.scene, vocab)
    }
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("sources", &self.sources)
            .finish_non_exhaustive()
    }
}

/// The parser for stdlib's lexicon, compiled once per process (what a [`Session`] over
/// stdlib parses with; tests and benches that parse against stdlib share it too).
pub fn stdlib_parser() -> Arc<instr::Parser> {
    static PARSER: OnceLock<Arc<instr::Parser>> = OnceLock::new();
    PARSER
        .get_or_init(|| Arc::new(instr::Parser::new(&stdlib::get().vocab)))
        .clone()
}

/// Grounding's word classes of stdlib's vocabulary, computed once per process.
fn stdlib_words() -> Arc<ground::WordClasses> {
    static WORDS: OnceLock<Arc<ground::WordClasses>> = OnceLock::new();
    WORDS
        .get_or_init(|| Arc::new(ground::WordClasses::from_vocab(&stdlib::get().vocab)))
        .clone()
}

/// The outcome of compiling an instruction or checking a plan.
#[derive(Clone, Debug, Default)]
pub struct Compilation {
    /// The plan IR, when no phase reported an error.
    pub plan: Option<ir::Plan>,
    pub diagnostics: Vec<Diagnostic>,
    /// The source of the instruction or plan file.
    pub source: SourceId,
    /// Intermediate results, for tools (`--explain`, the LSP, tests).
    pub draft: Vec<DraftStep>,
    pub grounded: Vec<GroundStep>,
    pub checked: Option<CheckedPlan>,
}

impl Compilation {
    pub fn has_errors(&self) -> bool {
        has_errors(&self.diagnostics)
    }
}

impl Default for Session {
    fn default() -> Self {
        Self::new()
    }
}

impl Session {
    /// A session over the embedded stdlib.
    pub fn new() -> Session {
        let std = stdlib::get();
        Session {
            sources: std.sources.clone(),
            vocab: std.vocab.clone(),
            parser: stdlib_parser(),
            vocab_id: 0,
            words: stdlib_words(),
            route: RouteState::Unset,
        }
    }

    /// A session for checking one of stdlib's own files (`stdlib/lexicon.nsv`): it holds
    /// only the stdlib files loaded before that one, so that the file is checked against
    /// what it builds on and not against itself (every declaration a duplicate, `E0802`).
    /// `None` when `path` is not a file of a `stdlib` directory that stdlib embeds.
    pub fn for_stdlib_file(path: &Path) -> Option<Session> {
        let name = path.file_name()?.to_str()?;
        if path.parent()?.file_name()? != "stdlib" {
            return None;
        }
        let i = stdlib::FILES.iter().position(|(f, _)| *f == name)?;
        let std = stdlib::load_files(&stdlib::FILES[..i]).ok()?;
        Some(Session {
            parser: Arc::new(instr::Parser::new(&std.vocab)),
            words: Arc::new(ground::WordClasses::from_vocab(&std.vocab)),
            vocab_id: NEXT_VOCAB_ID.fetch_add(1, Ordering::Relaxed),
            sources: std.sources,
            vocab: std.vocab,
            route: RouteState::Unset,
        })
    }

    /// Give the session a semantic route, or say why it has none (`N0203` then comes with
    /// the errors it could have addressed). Scenes prepared before keep what they had.
    pub fn set_route(&mut self, route: RouteState) {
        self.route = route;
    }

    pub fn route(&self) -> &RouteState {
        &self.route
    }

    /// Make `scene` ready for compiling many instructions in it (see [`PreparedScene`]).
    pub fn prepare<'s>(&self, scene: &'s Scene) -> PreparedScene<'s> {
        let vocab = &self.vocab;
        let mut index = ground::SceneIndex::with_words(scene, vocab, self.words.clone());
        index.route = self.route.route().cloned();
        let lookup = |n: &str| index.types_of(n, scene, vocab);
        let initial = check::Initial::of(scene, &lookup);
        let initial_note_json = initial
            .note
            .as_ref()
            .map(|d| render::to_json_value(d, &self.sources));
        PreparedScene {
            scene,
            vocab_id: self.vocab_id,
            index,
            initial,
            initial_note_json,
        }
    }

    /// stdlib's scene of that name.
    pub fn builtin_scene(&self, id: &str) -> Option<Scene> {
        stdlib::get().scene(id).cloned()
    }

    /// The default scene (stdlib's `kitchen`).
    pub fn default_scene(&self) -> Scene {
        self.builtin_scene(DEFAULT_SCENE).unwrap_or_default()
    }

    /// Load a scene file: a LIBERO `.bddl` task, or a `.nsv` file whose first scene
    /// (declared inline or imported from a `.bddl`) is used; a `.nsv` file's vocabulary
    /// declarations extend the session's vocabulary.
    pub fn load_scene(&mut self, path: &Path) -> (Option<Scene>, Vec<Diagnostic>) {
        let is_nsv = path.extension().is_some_and(|e| e == "nsv");
        if !is_nsv {
            return bddl::load(path, &mut self.sources);
        }
        let text = match crate::diag::input::read_source(path) {
            Ok(t) => t,
            Err(d) => return (None, vec![d]),
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        self.load_nsv_scene(&path.display().to_string(), &text, dir)
    }

    /// [`Session::load_scene`] for a text that is not a file (standard input): a BDDL task
    /// when its first token is `(` (after `;` comments), else a `.nsv` file whose imports
    /// are relative to `dir`. `name` names the source in diagnostics.
    pub fn load_scene_text(
        &mut self,
        name: &str,
        text: &str,
        dir: &Path,
    ) -> (Option<Scene>, Vec<Diagnostic>) {
        let bddl = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with(';'))
            .is_some_and(|l| l.starts_with('('));
        if bddl {
            let id = self.sources.add(name, text);
            let (scene, diags) = bddl::import(text, id, "stdin");
            return (Some(scene), diags);
        }
        self.load_nsv_scene(name, text, dir)
    }

    fn load_nsv_scene(
        &mut self,
        name: &str,
        text: &str,
        dir: &Path,
    ) -> (Option<Scene>, Vec<Diagnostic>) {
        let path = Path::new(name);
        let id = self.sources.add(name, text.to_string());
        let (tree, mut diags) = nsv::parse(&text, id);
        let (module, d) = nsv::lower(&tree, id);
        diags.extend(d);
        diags.extend(nsv::decl::check_against(&module, &self.vocab));
        diags.extend(self.extend(&module));
        if has_errors(&diags) {
            return (None, diags);
        }
        // The first scene of the file, in source order, declared or imported.
        let declared = module
            .scenes
            .first()
            .map(|s| (s.source_start(), SceneChoice::Declared(s.clone())));
        let imported = module
            .imports
            .first()
            .map(|i| (i.span.start, SceneChoice::Imported(i.clone())));
        let first = match (declared, imported) {
            (Some(a), Some(b)) => Some(if a.0 <= b.0 { a.1 } else { b.1 }),
            (a, b) => a.or(b).map(|x| x.1),
        };
        match first {
            Some(SceneChoice::Declared(mut s)) => {
                s.origin = Some(SceneOrigin::Nsv {
                    path: path.display().to_string(),
                });
                (Some(s), diags)
            }
            Some(SceneChoice::Imported(imp)) => {
                let (scene, d) = bddl::load(&dir.join(&imp.path), &mut self.sources);
                diags.extend(d.into_iter().map(|d| {
                    if matches!(d.code, Code::IoRead | Code::NotUtf8) && d.primary.is_none() {
                        d.at(id, imp.span.clone(), "imported here")
                    } else {
                        d
                    }
                }));
                (scene, diags)
            }
            None => {
                diags.push(
                    Diagnostic::new(Code::Usage, format!("`{}` declares no scene", path.display()))
                        .with_help("declare one with `scene NAME { ... }` or import a task file with `scene \"task.bddl\"`"),
                );
                (None, diags)
            }
        }
    }

    /// Add a `.nsv` module's vocabulary declarations to the session (`E0802` for names
    /// the vocabulary already has); the instruction parser is rebuilt when the lexicon
    /// changes.
    pub fn extend(&mut self, module: &nsv::decl::Module) -> Vec<Diagnostic> {
        let before = self.vocab.lexicon.clone();
        let diags = self.vocab.extend(module);
        self.vocab_id = NEXT_VOCAB_ID.fetch_add(1, Ordering::Relaxed);
        self.words = Arc::new(ground::WordClasses::from_vocab(&self.vocab));
        if self.vocab.lexicon != before {
            self.parser = Arc::new(instr::Parser::new(&self.vocab));
        }
        diags
    }

    /// Check steps that are already grounded (a `.nsv` plan: arguments are scene names,
    /// spans point into `source`) against a scene, through the same checker and IR
    /// emission as [`Session::compile`] and [`Session::check_plan`]. `instruction` goes
    /// into the IR document.
    pub fn check_steps(
        &mut self,
        source: SourceId,
        instruction: &str,
        steps: &[BoundStep],
        scene: &Scene,
        goal: SceneGoal,
    ) -> Compilation {
        let mut out = Compilation {
            source,
            ..Default::default()
        };
        let prepared = self.prepare(scene);
        self.finish(&mut out, instruction, &prepared, steps, goal, false);
        out
    }

    /// Compile an instruction against a scene.
    pub fn compile(&mut self, instruction: &str, scene: &Scene) -> Compilation {
        let prepared = self.prepare(scene);
        self.compile_in(instruction, &prepared)
    }

    /// Compile an instruction against a prepared scene: the same result as
    /// [`Session::compile`] with the scene, without redoing the per-scene work.
    pub fn compile_in(&mut self, instruction: &str, prepared: &PreparedScene) -> Compilation {
        if prepared.vocab_id != self.vocab_id {
            let fresh = self.prepare(prepared.scene);
            return self.compile_in(instruction, &fresh);
        }
        let mut out = self.compile_phases(instruction, prepared);
        if let RouteState::Off(reason) = &self.route {
            out.diagnostics
                .extend(semantic::off_note(reason, &out.diagnostics));
        }
        out
    }

    fn compile_phases(&mut self, instruction: &str, prepared: &PreparedScene) -> Compilation {
        let scene = prepared.scene;
        let source = self.sources.add("<instruction>", instruction);
        let mut out = Compilation {
            source,
            ..Default::default()
        };
        let (mut syntax, mut d) = self.parser.parse(instruction, source);
        let mut parser = self.parser.clone();
        if let Some(route) = self.route.route() {
            let vocab = &self.vocab;
            if let Some(r) = semantic::verbs::verb_route(route, vocab, instruction, source, &mut d)
            {
                (parser, syntax, d) = (r.parser, r.syntax, r.diags);
            }
        }
        out.diagnostics.extend(d);
        let (draft, d) = parser.lower(&syntax, &self.vocab, source);
        out.diagnostics.extend(d);
        // Ground what was understood even if some clause failed: every error is reported.
        let (grounded, d) = ground::ground(
            &draft,
            &syntax.mentions,
            scene,
            &self.vocab,
            &prepared.index,
            source,
        );
        out.diagnostics.extend(d);
        let mut grounded = grounded;
        out.diagnostics.extend(ground::merge_purposes(
            &mut grounded,
            &syntax.clauses,
            source,
        ));
        out.draft = draft;
        out.grounded = grounded;
        if out.has_errors() {
            return out;
        }
        let steps: Vec<BoundStep> = out
            .grounded
            .iter()
            .map(|g| BoundStep {
                op: g.op.clone(),
                args: g
                    .args
                    .iter()
                    .map(|a| (a.slot.clone(), a.value.clone()))
                    .collect(),
                span: Some(g.span.clone()),
                inserted: None,
                alternatives: g.alternatives.clone(),
            })
            .collect();
        let goal_mode = if scene.goal.is_empty() {
            SceneGoal::Ignore
        } else {
            SceneGoal::Complete
        };
        self.finish(&mut out, instruction, prepared, &steps, goal_mode, true);
        out
    }

    /// Check a plan file (IR document or the paper's strict array) against a scene: the
    /// given one, else the stdlib scene the document names, else the default scene.
    pub fn check_plan(&mut self, name: &str, text: &str, scene: Option<&Scene>) -> Compilation {
        let source = self.sources.add(name, text);
        let mut out = Compilation {
            source,
            ..Default::default()
        };
        let (ext, d) = external::parse(text, source);
        out.diagnostics.extend(d);
        let Some(ext) = ext else { return out };
        let scene = match scene {
            Some(s) => {
                if let (Some(id), Some(span)) = (&ext.scene, &ext.scene_span) {
                    if id != &s.id {
                        out.diagnostics.push(
                            Diagnostic::new(Code::SceneMismatch, format!("the plan was made for scene `{id}`, but is checked against `{}`", s.id))
                                .at(source, span.clone(), "made for this scene"),
                        );
                    }
                }
                s.clone()
            }
            None => match ext.scene.as_deref().and_then(|id| self.builtin_scene(id)) {
                Some(s) => s,
                None => {
                    if let (Some(id), Some(span)) = (&ext.scene, &ext.scene_span) {
                        out.diagnostics.push(
                            Diagnostic::new(Code::SceneMismatch, format!("scene `{id}` is not a stdlib scene; checking against `{DEFAULT_SCENE}`"))
                                .at(source, span.clone(), "unknown scene")
                                .with_help("pass the scene file with `--scene FILE`"),
                        );
                    }
                    self.default_scene()
                }
            },
        };
        let prepared = self.prepare(&scene);
        // Resolve loose names (a VLM writes "white_mug", "left_plate") like noun phrases.
        let mut steps = Vec::new();
        for st in &ext.steps {
            let prim = self.vocab.primitive(&st.op);
            let mut args = Vec::new();
            for a in &st.args {
                let param = prim.and_then(|p| p.param(&a.key));
                let value = match param {
                    Some(p) if p.keyword.is_some() => a.value.clone(),
                    Some(p) => {
                        match ground::resolve_name(
                            &a.value,
                            &p.types,
                            &scene,
                            &self.vocab,
                            &prepared.index,
                        ) {
                            Ok(v) => {
                                let have = prepared.types_of(&v, &self.vocab);
                                let at = Some((source, a.value_span.clone()));
                                out.diagnostics.extend(check::argument_type(
                                    &self.vocab,
                                    &st.op,
                                    p,
                                    &v,
                                    &have,
                                    at,
                                ));
                                v
                            }
                            Err(mut d) => {
                                d.primary = Some(crate::diag::Label {
                                    source,
                                    span: a.value_span.clone(),
                                    message: d
                                        .primary
                                        .as_ref()
                                        .map(|l| l.message.clone())
                                        .unwrap_or_else(|| "here".into()),
                                });
                                out.diagnostics.push(d);
                                a.value.clone()
                            }
                        }
                    }
                    // Unknown primitive or parameter: the checker reports it.
                    None => a.value.clone(),
                };
                args.push((a.key.clone(), value));
            }
            steps.push(BoundStep {
                op: st.op.clone(),
                args,
                span: Some(st.span.clone()),
                inserted: None,
                alternatives: Vec::new(),
            });
        }
        if out.has_errors() {
            return out;
        }
        let goal_mode = if scene.goal.is_empty() {
            SceneGoal::Ignore
        } else {
            SceneGoal::Require
        };
        let instruction = ext.instruction.clone().unwrap_or_default();
        self.finish(&mut out, &instruction, &prepared, &steps, goal_mode, false);
        out
    }

    /// Symbolic execution and IR emission.
    fn finish(
        &mut self,
        out: &mut Compilation,
        instruction: &str,
        prepared: &PreparedScene,
        steps: &[BoundStep],
        goal: SceneGoal,
        spans: bool,
    ) {
        let vocab = &self.vocab;
        let scene = prepared.scene;
        let types_of = |name: &str| prepared.types_of(name, vocab);
        let opts = CheckOptions {
            source: out.source,
            scene_goal: goal,
        };
        let (checked, d) = check::check(steps, scene, vocab, &types_of, &opts, &prepared.initial);
        out.diagnostics.extend(d);
        if !out.has_errors() {
            let notes = out
                .diagnostics
                .iter()
                .map(|d| match &prepared.initial_note_json {
                    // The scene's own note is the same in every compilation: rendered once.
                    Some(v) if prepared.initial.note.as_ref() == Some(d) => v.clone(),
                    _ => render::to_json_value(d, &self.sources),
                })
                .collect();
            out.plan = Some(emit::to_ir(instruction, &scene.id, &checked, spans, notes));
        }
        out.checked = Some(checked);
    }
}

enum SceneChoice {
    Declared(Scene),
    Imported(nsv::decl::SceneImport),
}

trait SourceStart {
    fn source_start(&self) -> usize;
}

impl SourceStart for Scene {
    /// Where a declared scene starts in its file (the first declaration it holds).
    fn source_start(&self) -> usize {
        self.entities()
            .filter_map(|e| e.span.as_ref().map(|s| s.start))
            .min()
            .unwrap_or(usize::MAX)
    }
}
