//! stdlib: the vocabulary and default scenes, written in `.nsv` and embedded in the binary.
//!
//! The files are loaded in a fixed order, each extending the vocabulary built from the
//! ones before it: `types.nsv`, `primitives.nsv`, `lexicon.nsv`, `categories.nsv`,
//! `wordnet.nsv`, `scenes.nsv`.
//!
//! [`get`] returns the process-wide copy (built once, on first use). Every
//! [`crate::vocab::DeclSite`] and scene span in it points into [`Stdlib::sources`]: a
//! driver that renders diagnostics mentioning stdlib declarations starts its own
//! [`Sources`] as a clone of `stdlib::get().sources` and adds the user's files after it,
//! so that stdlib's source ids stay valid.
//!
//! stdlib scenes must be written inline (`scene NAME { ... }`): loading stdlib reads no
//! files, so `scene "path"` imports in stdlib are errors. [`load`] and [`load_files`]
//! return `Err((sources, diagnostics))` instead of panicking; a unit test keeps the
//! embedded files free of diagnostics.
//!
//! What the files hold: `categories.nsv` has the 38 categories of `objects.json` (kinds,
//! affordance types, nouns and synonyms, colours and materials, every site LIBERO's files
//! use as a region with its types, nouns, `joint` and `default`), about 100 common
//! kitchen, living-room and study categories, and the word classes grounding reads
//! (`colour`, `generic_noun`). `wordnet.nsv` is generated from WordNet 3.0 by
//! `scripts/wordnet_lexicon.py` (reviewed senses in `stdlib/wordnet-review.toml`): one
//! `knowledge` statement per category and verb class (synonyms, hypernyms, glosses), read
//! by the semantic route only; nothing reads the database at run time. `scenes.nsv` has `kitchen` (the CLI's default scene: mug,
//! plate, bowl, basket, microwave, stove, three-drawer cabinet on LIBERO's 1.0 x 1.2 m
//! kitchen table; drawers and microwave closed, stove off; free places
//! `plate_left/right/front_region`, `stove_front_region`, `table_center`) and
//! `kitchen_two_plates` (two plates, two mugs: ambiguity). `tests/stdlib_scene.rs` checks
//! the categories against `objects.json` (sites, joints) and that the scenes' footprints
//! (objects.json bounding boxes, fixtures rotated by their yaw) stay on the table and do
//! not overlap.

use crate::diag::{has_errors, Code, Diagnostic, SourceId, Sources};
use crate::nsv::{self, decl::Module};
use crate::scene::{Scene, SceneOrigin};
use crate::vocab::Vocabulary;
use std::sync::OnceLock;

/// The embedded files, in load order: (file name, text).
pub const FILES: &[(&str, &str)] = &[
    ("types.nsv", include_str!("../../stdlib/types.nsv")),
    (
        "primitives.nsv",
        include_str!("../../stdlib/primitives.nsv"),
    ),
    ("lexicon.nsv", include_str!("../../stdlib/lexicon.nsv")),
    (
        "categories.nsv",
        include_str!("../../stdlib/categories.nsv"),
    ),
    ("wordnet.nsv", include_str!("../../stdlib/wordnet.nsv")),
    ("scenes.nsv", include_str!("../../stdlib/scenes.nsv")),
];

/// The display name of a stdlib file in diagnostics: `<stdlib>/types.nsv`.
pub fn display_name(file: &str) -> String {
    format!("<stdlib>/{file}")
}

/// One loaded stdlib file.
#[derive(Clone, Debug)]
pub struct StdlibModule {
    /// File name, e.g. `primitives.nsv`.
    pub file: &'static str,
    pub source: SourceId,
    pub module: Module,
}

#[derive(Clone, Debug)]
pub struct Stdlib {
    /// Everything the files declare.
    pub vocab: Vocabulary,
    /// The inline scenes of all files (origin [`SceneOrigin::Builtin`]), in order.
    pub scenes: Vec<Scene>,
    /// The lowered files, in load order.
    pub modules: Vec<StdlibModule>,
    /// The texts the spans above point into (one per file, ids in load order).
    pub sources: Sources,
    /// Warnings and notes the files produced (a loaded stdlib has no errors).
    pub diagnostics: Vec<Diagnostic>,
}

impl Stdlib {
    pub fn scene(&self, id: &str) -> Option<&Scene> {
        self.scenes.iter().find(|s| s.id == id)
    }
    /// The module loaded from `source`, if it is a stdlib file.
    pub fn module(&self, source: SourceId) -> Option<&StdlibModule> {
        self.modules.iter().find(|m| m.source == source)
    }
}

/// Load the embedded stdlib. `Err` holds every diagnostic (errors and others) with the
/// sources they point into.
pub fn load() -> Result<Stdlib, (Sources, Vec<Diagnostic>)> {
    load_files(FILES)
}

/// Load stdlib from the given (file name, text) pairs, in order (tests use it to load a
/// modified stdlib).
pub fn load_files(files: &[(&'static str, &str)]) -> Result<Stdlib, (Sources, Vec<Diagnostic>)> {
    let mut sources = Sources::new();
    let mut vocab = Vocabulary::default();
    let mut modules = Vec::new();
    let mut scenes: Vec<Scene> = Vec::new();
    let mut diags = Vec::new();
    for (file, text) in files {
        let id = sources.add(display_name(file), *text);
        let (tree, d) = nsv::parse(text, id);
        diags.extend(d);
        let (module, d) = nsv::lower(&tree, id);
        diags.extend(d);
        diags.extend(nsv::decl::check_against(&module, &vocab));
        diags.extend(vocab.extend(&module));
        for imp in &module.imports {
            diags.push(
                Diagnostic::new(Code::NsvMalformed, "stdlib cannot import scene files")
                    .at(id, imp.span.clone(), "an import in stdlib")
                    .with_help("write the scene inline: `scene NAME { ... }`"),
            );
        }
        for sc in &module.scenes {
            if let Some(prev) = scenes.iter().find(|s| s.id == sc.id) {
                let mut d = Diagnostic::new(
                    Code::NsvDuplicate,
                    format!("stdlib declares scene `{}` twice", sc.id),
                );
                d = match sc
                    .objects
                    .first()
                    .or(sc.fixtures.first())
                    .and_then(|e| e.span.clone())
                {
                    Some(sp) => d.at(id, sp, "in this scene"),
                    None => d,
                };
                if let (Some(src), Some(sp)) = (
                    prev.source,
                    prev.entities().next().and_then(|e| e.span.clone()),
                ) {
                    d = d.with_label(src, sp, "first declared in this scene");
                }
                diags.push(d);
                continue;
            }
            let mut sc = sc.clone();
            sc.origin = Some(SceneOrigin::Builtin {
                name: sc.id.clone(),
            });
            scenes.push(sc);
        }
        modules.push(StdlibModule {
            file,
            source: id,
            module,
        });
    }
    if has_errors(&diags) {
        return Err((sources, diags));
    }
    Ok(Stdlib {
        vocab,
        scenes,
        modules,
        sources,
        diagnostics: diags,
    })
}

/// The embedded stdlib, loaded once.
///
/// # Panics
/// If the embedded files have errors: that is a bug in nsvla (a unit test loads them),
/// and the panic message holds the rendered diagnostics.
pub fn get() -> &'static Stdlib {
    static STDLIB: OnceLock<Stdlib> = OnceLock::new();
    STDLIB.get_or_init(|| match load() {
        Ok(s) => s,
        Err((sources, diags)) => {
            let text = crate::diag::render::to_text(&diags, &sources, Default::default());
            panic!("the embedded stdlib does not load:\n{text}")
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vocab::Term;

    #[test]
    fn embedded_stdlib_loads_without_diagnostics() {
        let s = match load() {
            Ok(s) => s,
            Err((sources, diags)) => {
                panic!(
                    "{}",
                    crate::diag::render::to_text(&diags, &sources, Default::default())
                )
            }
        };
        assert!(s.diagnostics.is_empty(), "{:?}", s.diagnostics);
        assert_eq!(s.modules.len(), FILES.len());
    }

    #[test]
    fn every_category_and_verb_class_knows_what_wordnet_says_of_it() {
        use crate::vocab::KnowledgeOf;
        let v = &get().vocab;
        for c in &v.categories {
            assert!(
                v.knowledge(KnowledgeOf::Category, &c.name).is_some(),
                "no knowledge of {} (scripts/wordnet_lexicon.py generate --strict)",
                c.name
            );
        }
        let stove = v.knowledge(KnowledgeOf::Category, "flat_stove").unwrap();
        assert!(stove.synonyms.iter().any(|s| s == "kitchen range"));
        assert!(stove.hypernyms.iter().any(|s| s == "kitchen appliance"));
        let basket = v.knowledge(KnowledgeOf::Category, "basket").unwrap();
        assert!(
            basket.glosses[0].contains("container"),
            "{:?}",
            basket.glosses
        );
        let door = v
            .knowledge(KnowledgeOf::Category, "sliding_cabinet")
            .unwrap();
        assert_eq!(door.parts, ["sliding door"]);
        assert!(door.senses.is_empty() && !door.kind_of.is_empty());
        let place = v.knowledge(KnowledgeOf::Verb, "place").unwrap();
        assert!(place.synonyms.iter().any(|s| s == "lay"));
        assert!(place.doc.as_deref().unwrap().contains("held object"));
    }

    #[test]
    fn agreed_vocabulary_is_there() {
        let v = &get().vocab;
        let types: Vec<&str> = v.types.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(
            types,
            [
                "Thing",
                "Graspable",
                "Pushable",
                "Surface",
                "Container",
                "Openable",
                "Switchable",
                "Rotatable",
                "Region",
                "Fixture"
            ]
        );
        assert!(v.is_subtype("Graspable", "Pushable"));
        assert!(v.is_subtype("Graspable", "Thing"));
        assert!(!v.is_subtype("Surface", "Graspable"));
        let prims: Vec<&str> = v.primitives.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            prims,
            [
                "pick",
                "place_on",
                "place_in",
                "place_rel",
                "push_to",
                "open",
                "close",
                "turn_on",
                "turn_off",
                "rotate",
                "push",
                "push_in"
            ]
        );
        let place_in = v.primitive("place_in").unwrap();
        assert_eq!(place_in.param("support").unwrap().name, "container");
        assert_eq!(
            place_in.pre[1].when,
            Some(("container".into(), "Openable".into()))
        );
        assert_eq!(place_in.pre[1].hint.as_deref(), Some("open it first"));
        let pick = v.primitive("pick").unwrap();
        assert_eq!(pick.effects.len(), 4);
        assert!(
            pick.effects[2].negated
                && pick.effects[2].args == [Term::Param("object".into()), Term::Wildcard]
        );
        let rel = v.primitive("place_rel").unwrap();
        assert_eq!(rel.params[1].keyword.as_ref().unwrap().len(), 5);
        assert_eq!(
            v.primitive("push_to").unwrap().params[1].types,
            ["Surface", "Region"]
        );
        let rotated = v.predicates.iter().find(|p| p.name == "Rotated").unwrap();
        assert_eq!(
            rotated.keywords[1].as_deref(),
            Some(&["left".to_string(), "right".to_string()][..])
        );
        assert!(pick.doc.as_deref().unwrap().starts_with("Grasp an object"));
        // Sites point into stdlib's sources.
        let src = pick.site.source.unwrap();
        assert_eq!(&get().sources.text(src)[pick.site.span.clone()], "pick");
    }

    #[test]
    fn broken_stdlib_is_an_error_not_a_panic() {
        let files: &[(&'static str, &str)] = &[
            ("types.nsv", "type A: B\n"),
            ("x.nsv", "type A\nprimitive p(o: A) {\n  pre Zz(o)\n}\n"),
        ];
        let Err((sources, diags)) = load_files(files) else {
            panic!("loaded")
        };
        let codes: Vec<&str> = diags.iter().map(|d| d.code.as_str()).collect();
        assert_eq!(codes, ["E0803", "E0804", "E0802"]);
        assert_eq!(sources.iter().count(), 2);
    }
}
