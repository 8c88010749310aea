//! `Session::prepare` + `Session::compile_in` (a scene's per-scene work done once) give the
//! same result as `Session::compile` with the bare scene, and a prepared scene that is
//! stale (the vocabulary changed after it was prepared) is not used as it is.

use nsvla_compiler::driver::Session;
use nsvla_compiler::nsv;
use nsvla_compiler::scene::{Atom, Entity, EntityKind};
use std::path::Path;

fn json(out: &nsvla_compiler::driver::Compilation) -> String {
    serde_json::to_string(&out.plan).expect("serialises")
}

#[test]
fn compile_in_equals_compile_on_every_development_task() {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/libero"));
    let mut s = Session::new();
    let mut n = 0;
    for path in nsvla_compiler::devset::task_files(dir) {
        let (scene, _) = s.load_scene(&path);
        let scene = scene.expect("development scenes load");
        let text = scene.language.clone().expect("task files have a language");
        let prepared = s.prepare(&scene);
        // Twice in the prepared scene: nothing of one compilation leaks into the next.
        for _ in 0..2 {
            let a = s.compile(&text, &scene);
            let b = s.compile_in(&text, &prepared);
            assert!(a.plan.is_some(), "{}", path.display());
            assert_eq!(json(&a), json(&b), "{}", path.display());
            assert_eq!(a.diagnostics.len(), b.diagnostics.len());
            for (x, y) in a.diagnostics.iter().zip(&b.diagnostics) {
                assert_eq!((x.code, &x.message), (y.code, &y.message));
            }
        }
        n += 1;
    }
    assert_eq!(n, 40);
}

#[test]
fn a_scene_prepared_before_the_vocabulary_changed_is_prepared_again() {
    let mut s = Session::new();
    let mut scene = s.default_scene();
    // A thing of a category stdlib does not know: named only by its own words (`gizmo`).
    let table = scene.fixtures[0].name.clone();
    scene.objects.push(Entity {
        name: "gizmo_1".into(),
        category: "gizmo".into(),
        kind: EntityKind::Object,
        span: None,
    });
    let region = scene
        .regions
        .iter()
        .find(|r| r.target == table && !r.ranges.is_empty())
        .expect("the default scene has a table region")
        .name
        .clone();
    scene
        .init
        .push(Atom::new("On", ["gizmo_1", region.as_str()]));
    let stale = s.prepare(&scene);
    assert!(s.compile_in("pick up the widget", &stale).plan.is_none());
    // The vocabulary learns that a gizmo is a widget.
    let text = "category gizmo: Graspable {\n  noun \"widget\"\n}\n";
    let id = s.sources.add("gizmo.nsv", text);
    let (file, _) = nsv::parse(text, id);
    let (module, d) = nsv::lower(&file, id);
    assert!(d.is_empty(), "{d:?}");
    assert!(s.extend(&module).is_empty());
    let fresh = s.compile("pick up the widget", &scene);
    let through_stale = s.compile_in("pick up the widget", &stale);
    assert!(fresh.plan.is_some(), "{:?}", fresh.diagnostics);
    assert_eq!(json(&fresh), json(&through_stale));
}
