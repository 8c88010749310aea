//! BDDL importer fixtures: every LIBERO task file imports without errors (its scene summary
//! and any warnings are snapshotted), and each malformed file under `fixtures/bddl/` gets
//! its diagnostics snapshotted together with its source.

use nsvla_compiler::diag::render::{to_text, TextOptions};
use nsvla_compiler::diag::{has_errors, Sources};
use nsvla_compiler::scene::{bddl, Scene};
use std::fmt::Write;

fn import(path: &std::path::Path) -> (Scene, String, bool) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut sources = Sources::new();
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let id = sources.add(name, text.clone());
    let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
    let (scene, diags) = bddl::import(&text, id, &stem);
    let rendered = to_text(&diags, &sources, TextOptions::default());
    (scene, rendered, has_errors(&diags))
}

/// A readable summary of a scene (what the snapshot shows).
pub fn summary(s: &Scene) -> String {
    let mut o = String::new();
    writeln!(o, "problem: {}", s.problem.as_deref().unwrap_or("-")).unwrap();
    writeln!(o, "language: {}", s.language.as_deref().unwrap_or("-")).unwrap();
    for e in s.entities() {
        writeln!(o, "{:?} {} - {}", e.kind, e.name, e.category).unwrap();
    }
    for r in &s.regions {
        let ranges: Vec<String> = r
            .ranges
            .iter()
            .map(|q| format!("({} {} {} {})", q[0], q[1], q[2], q[3]))
            .collect();
        let yaw = r
            .yaw
            .map(|y| format!(" yaw ({} {})", y[0], y[1]))
            .unwrap_or_default();
        writeln!(
            o,
            "region {} [{} of {}] {}{}",
            r.name,
            r.local,
            r.target,
            ranges.join(" "),
            yaw
        )
        .unwrap();
    }
    for a in &s.init {
        writeln!(o, "init {a}").unwrap();
    }
    for a in &s.goal {
        writeln!(o, "goal {a}").unwrap();
    }
    writeln!(o, "obj_of_interest: {}", s.obj_of_interest.join(", ")).unwrap();
    o
}

#[test]
fn libero_tasks_import_cleanly() {
    let mut count = 0;
    insta::glob!("../../tests/libero", "*/*.bddl", |path| {
        count += 1;
        let (scene, rendered, errors) = import(path);
        assert!(!errors, "{}: {rendered}", path.display());
        // The invariants of an imported scene.
        let mut names: Vec<&str> = scene
            .entities()
            .map(|e| e.name.as_str())
            .chain(scene.regions.iter().map(|r| r.name.as_str()))
            .collect();
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(n, names.len(), "duplicate names in {}", path.display());
        for a in scene.init.iter().chain(&scene.goal) {
            assert!(
                a.args.iter().all(|x| scene.has_name(x)),
                "{a} in {}",
                path.display()
            );
        }
        assert_eq!(scene.init.len(), scene.init_spans.len());
        assert!(!scene.goal.is_empty() && scene.language.is_some());
        let text = std::fs::read_to_string(path).unwrap();
        let lspan = scene.language_span.clone().unwrap();
        assert_eq!(
            text[lspan].split_whitespace().collect::<Vec<_>>().join(" "),
            *scene.language.as_ref().unwrap()
        );
        insta::assert_snapshot!(format!(
            "{}\n--- diagnostics ---\n{}",
            summary(&scene),
            rendered
        ));
    });
    assert_eq!(count, 40);
}

#[test]
fn malformed_files_get_diagnostics() {
    insta::glob!("fixtures/bddl", "*.bddl", |path| {
        let text = std::fs::read_to_string(path).unwrap();
        let (scene, rendered, _) = import(path);
        assert!(
            !rendered.is_empty(),
            "{} produced no diagnostics",
            path.display()
        );
        insta::assert_snapshot!(format!(
            "{text}\n--- diagnostics ---\n{rendered}\n--- scene ---\n{}",
            summary(&scene)
        ));
    });
}
