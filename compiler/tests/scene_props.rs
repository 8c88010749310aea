//! Properties of the BDDL importer and of grounding: they never panic, and every span
//! they report lies inside its source on char boundaries.

use nsvla_compiler::diag::{Diagnostic, SourceId};
use nsvla_compiler::driver;
use nsvla_compiler::ground;
use nsvla_compiler::scene::bddl;
use nsvla_compiler::stdlib;
use proptest::prelude::*;
use std::path::Path;

fn spans_ok(diags: &[Diagnostic], id: SourceId, text: &str) -> Result<(), TestCaseError> {
    for d in diags {
        for l in d.primary.iter().chain(&d.secondary) {
            if l.source == id {
                prop_assert!(
                    l.span.start <= l.span.end && l.span.end <= text.len(),
                    "{:?} out of {}",
                    l.span,
                    text.len()
                );
                prop_assert!(
                    text.is_char_boundary(l.span.start) && text.is_char_boundary(l.span.end)
                );
            }
        }
        for f in &d.fixes {
            if f.source == id {
                prop_assert!(
                    f.span.end <= text.len()
                        && text.is_char_boundary(f.span.start)
                        && text.is_char_boundary(f.span.end)
                );
            }
        }
    }
    Ok(())
}

fn libero_texts() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/libero");
    let mut out = Vec::new();
    for suite in [
        "libero_10",
        "libero_goal",
        "libero_object",
        "libero_spatial",
    ] {
        let mut files: Vec<_> = std::fs::read_dir(root.join(suite))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        out.extend(files.iter().map(|f| std::fs::read_to_string(f).unwrap()));
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn bddl_import_never_panics_on_any_text(text in "\\PC{0,300}") {
        let (scene, diags) = bddl::import(&text, SourceId(0), "x");
        spans_ok(&diags, SourceId(0), &text)?;
        for a in scene.init.iter().chain(&scene.goal) {
            prop_assert!(a.args.iter().all(|x| scene.has_name(x)));
        }
    }

    #[test]
    fn bddl_import_survives_damaged_libero_files(
        file in 0usize..40,
        cut in 0usize..6000,
        len in 0usize..40,
        insert in prop::sample::select(vec!["", "(", ")", "((", "))", "(:init", "é", "(On a b)", "nan", "-"]),
    ) {
        let texts = libero_texts();
        let mut text = texts[file % texts.len()].clone();
        let mut a = cut.min(text.len());
        while !text.is_char_boundary(a) { a -= 1; }
        let mut b = (a + len).min(text.len());
        while !text.is_char_boundary(b) { b -= 1; }
        text.replace_range(a..b.max(a), insert);
        let (scene, diags) = bddl::import(&text, SourceId(0), "x");
        spans_ok(&diags, SourceId(0), &text)?;
        let mut names: Vec<&str> = scene.entities().map(|e| e.name.as_str()).chain(scene.regions.iter().map(|r| r.name.as_str())).collect();
        let n = names.len();
        names.sort();
        names.dedup();
        prop_assert_eq!(n, names.len(), "duplicate names survived");
        for a in scene.init.iter().chain(&scene.goal) {
            prop_assert!(a.args.iter().all(|x| scene.has_name(x)));
        }
    }

    #[test]
    fn grounding_never_panics(
        words in prop::collection::vec(prop::sample::select(vec![
            "put", "the", "mug", "on", "plate", "it", "and", "left", "both", "bowls", "bowl", "in", "drawer",
            "open", "close", "of", "cabinet", "to", "right", "next", "between", "ramekin", "red", "first",
            "them", "inside", "top", "microwave", "basket", "stove", "turn", "pick", "up", "front", "one",
            "white", "plates", "two", "then", "push", "middle", "table", "center", "cookie", "box",
        ]), 1..14),
        which in 0usize..3,
    ) {
        let text = words.join(" ");
        let std = stdlib::get();
        let mut sources = std.sources.clone();
        let scene = match which {
            0 => std.scene("kitchen").unwrap().clone(),
            1 => std.scene("kitchen_two_plates").unwrap().clone(),
            _ => {
                let t = libero_texts()[30].clone();
                let id = sources.add("t.bddl", t.clone());
                bddl::import(&t, id, "t").0
            }
        };
        let id = sources.add("<instruction>", text.clone());
        let parser = driver::stdlib_parser();
        let (ins, _) = parser.parse(&text, id);
        let (drafts, _) = parser.lower(&ins, &std.vocab, id);
        let index = ground::SceneIndex::new(&scene, &std.vocab);
        let (steps, diags) = ground::ground(&drafts, &scene, &std.vocab, &index, id);
        spans_ok(&diags, id, &text)?;
        // Every grounded step binds every parameter to a scene name or a keyword.
        for s in &steps {
            let p = std.vocab.primitive(&s.op).unwrap();
            prop_assert_eq!(s.args.len(), p.params.len());
            for (a, q) in s.args.iter().zip(&p.params) {
                match &q.keyword {
                    Some(k) => prop_assert!(k.contains(&a.value)),
                    None => {
                        prop_assert!(scene.has_name(&a.value), "{} is not in the scene", a.value);
                        let have = ground::types_of(&a.value, &scene, &std.vocab);
                        prop_assert!(
                            have.iter().any(|h| q.types.iter().any(|w| std.vocab.is_subtype(h, w))),
                            "{} ({:?}) does not fit {}: {:?}", a.value, have, q.name, q.types
                        );
                    }
                }
            }
        }
    }
}
