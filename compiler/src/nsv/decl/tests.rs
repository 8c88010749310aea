use super::*;
use crate::diag::{Code, SourceId};
use crate::nsv::parse;
use crate::scene::Atom;
use crate::vocab::{CategoryKind, Literal, Term as VTerm};

fn lower_ok(text: &str) -> Module {
    let (f, d) = parse(text, SourceId(7));
    assert!(d.is_empty(), "{d:#?}");
    let (m, d) = lower(&f, SourceId(7));
    assert!(d.is_empty(), "{d:#?}");
    m
}

const FILE: &str = include_str!("../../../tests/nsv/valid_everything.nsv");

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
    assert!(matches!(&t.expects[2].kind, ExpectKind::Plan { name, .. } if name == "wipe_drawer"));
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
fn a_knowledge_statement_lowers_to_the_lexical_facts_of_its_category() {
    let m = lower_ok(
        "/// the cooking sense\nknowledge category flat_stove {\n  sense \"stove%1:06:00::\"\n  synonym \"range\", \"kitchen range\"\n  hypernym \"kitchen appliance\"\n  gloss \"a kitchen appliance used for cooking food\"\n}\nknowledge verb pick {\n  synonym \"lift\"\n}\n",
    );
    let k = &m.knowledge[0];
    assert_eq!(k.of, crate::vocab::KnowledgeOf::Category);
    assert_eq!(k.synonyms, ["range", "kitchen range"]);
    assert_eq!(k.hypernyms, ["kitchen appliance"]);
    assert_eq!(k.doc.as_deref(), Some("the cooking sense"));
    assert_eq!(m.knowledge[1].of, crate::vocab::KnowledgeOf::Verb);
    assert!(m
        .uses
        .iter()
        .any(|u| u.name == "flat_stove" && u.kind == UseKind::AnyCategory));
}

#[test]
fn a_knowledge_statement_about_an_unknown_category_or_twice_about_one_is_an_error() {
    let text = "knowledge category no_such_thing {\n  synonym \"x\"\n}\nknowledge verb pick {}\nknowledge verb pick {}\nknowledge thing x {}\nknowledge category plate {\n  colour \"white\"\n}\n";
    let (f, _) = parse(text, SourceId(7));
    let (m, d) = lower(&f, SourceId(7));
    let codes: Vec<Code> = d.iter().map(|d| d.code).collect();
    assert_eq!(
        codes,
        [
            Code::NsvDuplicate,
            Code::NsvMalformed,
            Code::NsvUnknownKeyword
        ],
        "{d:#?}"
    );
    let d = check_against(&m, &crate::stdlib::get().vocab);
    assert_eq!(d.len(), 1, "{d:#?}");
    assert_eq!(d[0].code, Code::NsvUnknownCategory);
}
