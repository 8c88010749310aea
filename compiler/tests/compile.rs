//! End-to-end fixtures of the compile driver: `fixtures/compile/*.case`.
//!
//! A case is a header of `key: value` lines, then optionally `plan:` and an external plan
//! (JSON) up to the end of the file:
//!
//! ```text
//! # what the case shows (comments are kept in the snapshot)
//! scene: stdlib:kitchen          (or a path under the repository's tests/, or ./FILE here)
//! instruction: put the mug in the microwave
//! ```
//!
//! Instructions go through `Session::compile`, plans through `Session::check_plan`. The
//! snapshot shows the case itself, the plan (as `nsvlac compile` prints it) and every
//! diagnostic rendered as a terminal shows it, so a reviewer reads source and error together.
//! Every emitted plan is also validated against the published JSON Schema.

use nsvla_compiler::diag::render::{to_text, TextOptions};
use nsvla_compiler::driver::{Compilation, Session};
use nsvla_compiler::ir::schema::{self, Form};
use nsvla_compiler::ir::text::plan_text;
use nsvla_compiler::scene::Scene;
use std::path::{Path, PathBuf};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/compile")
}

fn scene(session: &mut Session, reference: &str) -> Scene {
    if let Some(name) = reference.strip_prefix("stdlib:") {
        return session
            .builtin_scene(name)
            .unwrap_or_else(|| panic!("no stdlib scene {name}"));
    }
    let path = match reference.strip_prefix("./") {
        Some(rel) => fixtures().join(rel),
        None => Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../tests")
            .join(reference),
    };
    let (scene, diags) = session.load_scene(&path);
    scene.unwrap_or_else(|| panic!("{reference} does not load: {diags:?}"))
}

fn run_case(text: &str) -> (Session, Compilation) {
    let mut session = Session::new();
    let (header, plan) = match text.find("\nplan:\n") {
        Some(i) => (&text[..i], Some(&text[i + "\nplan:\n".len()..])),
        None => (text, None),
    };
    let field = |key: &str| {
        header.lines().find_map(|l| {
            l.strip_prefix(key)
                .and_then(|r| r.strip_prefix(':'))
                .map(|v| v.trim().to_string())
        })
    };
    let scene_ref = field("scene");
    let out = match plan {
        Some(plan) => {
            let scene = scene_ref.map(|r| scene(&mut session, &r));
            session.check_plan("plan.json", plan, scene.as_ref())
        }
        None => {
            let scene = match scene_ref {
                Some(r) => scene(&mut session, &r),
                None => session.default_scene(),
            };
            let instruction = field("instruction")
                .or_else(|| scene.language.clone())
                .expect("a case needs an instruction, a plan or a scene with a language");
            session.compile(&instruction, &scene)
        }
    };
    (session, out)
}

#[test]
fn cases() {
    insta::glob!("fixtures/compile", "*.case", |path| {
        let text = std::fs::read_to_string(path).unwrap();
        let (session, out) = run_case(&text);
        let plan = match &out.plan {
            Some(plan) => {
                let value = serde_json::to_value(plan).unwrap();
                let errors = schema::validate(&value, Form::Document);
                assert!(
                    errors.is_empty(),
                    "{}: emitted plan violates the schema: {errors:?}",
                    path.display()
                );
                assert!(!out.has_errors(), "a plan was emitted despite errors");
                plan_text(plan)
            }
            None => {
                assert!(out.has_errors(), "{}: no plan and no error", path.display());
                "(none)\n".to_string()
            }
        };
        let rendered = to_text(
            &out.diagnostics,
            &session.sources,
            TextOptions { color: false },
        );
        insta::assert_snapshot!(format!(
            "{}\n--- plan ---\n{plan}--- diagnostics ---\n{rendered}",
            text.trim_end()
        ));
    });
}

/// Every diagnostic code of the compiler and the CLI (E00xx-E08xx) is shown by at least one snapshot or integration test, so a
/// reviewer can see each message as a user meets it. Codes that no input file can
/// produce are listed here with the reason.
#[test]
fn every_code_has_a_fixture() {
    const NOT_FROM_INPUT: &[(&str, &str)] = &[
        (
            "E0002",
            "a write fails only on a full or read-only file system, which CI (root) cannot stage",
        ),
        (
            "E0099",
            "an internal error is a bug; the panic hook is exercised by no input by design",
        ),
        (
            "E0113",
            "a lexicon frame names an undeclared primitive: stdlib is checked at build time",
        ),
    ];
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut text = String::new();
    let mut stack = vec![root.join("compiler/tests"), root.join("tests")];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "snap" || x == "rs") {
                text.push_str(&std::fs::read_to_string(&p).unwrap_or_default());
            }
        }
    }
    let missing: Vec<&str> = nsvla_compiler::diag::Code::ALL
        .iter()
        .map(|c| c.as_str())
        // E09xx belong to the runtime (simulator, demos, training): its own tests cover them.
        .filter(|c| !c[1..].starts_with("09"))
        .filter(|c| !NOT_FROM_INPUT.iter().any(|(n, _)| n == c))
        .filter(|c| !text.contains(&format!("[{c}]")) && !text.contains(&format!("\"{c}\"")))
        .collect();
    assert!(missing.is_empty(), "codes without a fixture: {missing:?}");
}

mod props {
    //! The whole driver never panics: arbitrary text as an instruction, instruction-like
    //! word salads, and arbitrary or JSON-like text as an external plan. Every diagnostic's
    //! span lies on character boundaries of its source.
    use nsvla_compiler::diag::Diagnostic;
    use nsvla_compiler::driver::{Compilation, Session};
    use proptest::prelude::*;

    const WORDS: &[&str] = &[
        "put",
        "the",
        "mug",
        "on",
        "plate",
        "and",
        "then",
        "open",
        "microwave",
        "it",
        "in",
        "close",
        "left",
        "right",
        "bowl",
        "between",
        "drawer",
        "top",
        "turn",
        "off",
        "stove",
        "push",
        "to",
        "front",
        "of",
        ",",
        ";",
        "please",
        "both",
        "them",
        "'s",
        "-",
        "pick",
        "up",
        "white",
        "yellow",
        "inside",
        "next",
        "after",
        "that",
        "rotate",
        "knob",
    ];
    const JSON: &[&str] = &[
        "[",
        "]",
        "{",
        "}",
        ",",
        ":",
        "\"op\"",
        "\"args\"",
        "\"pick\"",
        "\"place_on\"",
        "\"object\"",
        "\"support\"",
        "\"mug\"",
        "\"plate\"",
        "\"version\"",
        "\"nsvla.plan/1\"",
        "\"steps\"",
        "\"span\"",
        "[0, 3]",
        "null",
        "3",
        "\"\\u00e9\"",
    ];

    fn spans_sound(session: &Session, out: &Compilation) -> Result<(), TestCaseError> {
        let check = |d: &Diagnostic| -> Result<(), TestCaseError> {
            for l in d.primary.iter().chain(d.secondary.iter()) {
                let text = &session.sources.get(l.source).expect("source exists").text;
                prop_assert!(l.span.start <= l.span.end && l.span.end <= text.len());
                prop_assert!(
                    text.is_char_boundary(l.span.start) && text.is_char_boundary(l.span.end)
                );
            }
            Ok(())
        };
        for d in &out.diagnostics {
            check(d)?;
        }
        prop_assert!(out.plan.is_none() || !out.has_errors());
        Ok(())
    }

    fn salad(words: &'static [&'static str]) -> impl Strategy<Value = String> {
        prop::collection::vec(prop::sample::select(words), 0..14).prop_map(|w| w.join(" "))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        #[test]
        fn compile_never_panics(text in any::<String>()) {
            let mut s = Session::new();
            let scene = s.default_scene();
            let out = s.compile(&text, &scene);
            spans_sound(&s, &out)?;
        }

        #[test]
        fn compile_word_salad_never_panics(text in salad(WORDS)) {
            let mut s = Session::new();
            let scene = s.default_scene();
            let out = s.compile(&text, &scene);
            spans_sound(&s, &out)?;
        }

        #[test]
        fn check_plan_never_panics(text in prop_oneof![any::<String>(), salad(JSON)]) {
            let mut s = Session::new();
            let out = s.check_plan("plan.json", &text, None);
            spans_sound(&s, &out)?;
        }
    }
}
