//! The `.nsv` test runner and plan checks (`nsvla_compiler::nsvtest`): results, diffs and
//! where the diagnostics point.

use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_compiler::driver::Session;
use nsvla_compiler::nsvtest::{self, FailureKind, Loaded};

fn load(text: &str) -> (Session, Loaded) {
    let mut s = Session::new();
    let l = nsvtest::load_text(&mut s, "t.nsv", text, None);
    (s, l)
}

/// The text a diagnostic's primary label covers.
fn covered<'a>(d: &Diagnostic, sources: &'a Sources) -> &'a str {
    let p = d.primary.as_ref().expect("a primary label");
    &sources.text(p.source)[p.span.clone()]
}

const KITCHEN: &str = r#"
plan forgets_to_open {
  pick akita_black_bowl_1
  place_in akita_black_bowl_1 wooden_cabinet_1_top_region
}
plan fine {
  pick porcelain_mug_1
  place_on porcelain_mug_1 plate_1
}
plan typo {
  pick porcelain_mug
}
"#;

#[test]
fn a_plan_that_violates_a_precondition_fails_at_its_step() {
    let (mut s, l) = load(KITCHEN);
    assert!(
        l.diagnostics.iter().all(|d| !d.is_error()),
        "{:#?}",
        l.diagnostics
    );
    let checks = nsvtest::check_plans(&mut s, &l);
    let names: Vec<&str> = checks.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["forgets_to_open", "fine", "typo"]);

    let bad = &checks[0].1;
    let e: Vec<&Diagnostic> = bad.diagnostics.iter().filter(|d| d.is_error()).collect();
    assert_eq!(e.len(), 1, "{e:#?}");
    assert_eq!(e[0].code, Code::UnmetPrecondition);
    assert_eq!(e[0].primary.as_ref().unwrap().source, l.source);
    assert_eq!(
        covered(e[0], &s.sources),
        "place_in akita_black_bowl_1 wooden_cabinet_1_top_region"
    );
    assert!(
        e[0].message.contains("Open(wooden_cabinet_1_top_region)"),
        "{}",
        e[0].message
    );

    let fine = &checks[1].1;
    assert!(fine.ran && !nsvla_compiler::diag::has_errors(&fine.diagnostics));
    assert_eq!(
        fine.steps,
        ["pick porcelain_mug_1", "place_on porcelain_mug_1 plate_1"]
    );

    let typo = &checks[2].1;
    let d = &typo.diagnostics[0];
    assert_eq!(d.code, Code::NsvUnknownSceneName);
    assert_eq!(covered(d, &s.sources), "porcelain_mug");
    assert_eq!(d.fixes[0].replacement, "porcelain_mug_1");
    assert!(!typo.ran);
}

#[test]
fn a_plan_a_test_expects_to_fail_is_left_to_the_test() {
    let text =
        format!("{KITCHEN}\ntest \"t\" {{\n  check forgets_to_open\n  expect error E0401\n}}\n");
    let (mut s, l) = load(&text);
    let checks = nsvtest::check_plans(&mut s, &l);
    assert!(checks.iter().all(|(n, _)| n != "forgets_to_open"));
    let results = nsvtest::run_tests(&mut s, &l);
    assert!(results[0].passed(), "{:#?}", results[0].failures);
}

#[test]
fn failures_carry_expected_and_actual() {
    let text = r#"
plan into_basket {
  pick porcelain_mug_1
  place_in porcelain_mug_1 basket_1_contain_region
}
test "wrong" {
  compile "put the mug on the plate"
  expect plan into_basket
  expect ops pick, place_in
  expect goal In(porcelain_mug_1, basket_1_contain_region)
  expect error E0201
}
"#;
    let (mut s, l) = load(text);
    let r = &nsvtest::run_tests(&mut s, &l)[0];
    assert!(!r.passed());
    let kinds: Vec<FailureKind> = r.failures.iter().map(|f| f.kind).collect();
    assert_eq!(
        kinds,
        [
            FailureKind::Plan,
            FailureKind::Ops,
            FailureKind::Goal,
            FailureKind::MissingCode
        ]
    );
    let plan = &r.failures[0];
    assert_eq!(
        plan.actual,
        ["pick porcelain_mug_1", "place_on porcelain_mug_1 plate_1"]
    );
    let diff = plan.diff();
    assert!(
        diff.contains("- place_in porcelain_mug_1 basket_1_contain_region"),
        "{diff}"
    );
    assert!(
        diff.contains("+ place_on porcelain_mug_1 plate_1"),
        "{diff}"
    );
    assert!(diff.contains("  pick porcelain_mug_1"), "{diff}");
    assert_eq!(r.failures[1].expected, ["pick", "place_in"]);
    assert_eq!(r.failures[1].actual, ["pick", "place_on"]);
    assert_eq!(r.failures[2].actual, ["On(porcelain_mug_1, plate_1)"]);
    // Each failure points at its expectation.
    let text_of = |f: &nsvtest::Failure| &text[f.span.clone()];
    assert_eq!(text_of(&r.failures[1]), "expect ops pick, place_in");
    assert_eq!(text_of(&r.failures[3]), "expect error E0201");
    let d = r.failures[0].to_diagnostic(l.source, &r.name);
    assert_eq!(d.code, Code::NsvTestFailed);
}

#[test]
fn instruction_diagnostics_point_into_the_string_literal() {
    let text = r#"
scene two {
  fixture main_table: kitchen_table
  object plate_1: plate
  object plate_2: plate
  object porcelain_mug_1: porcelain_mug
}
test "ambiguous" {
  compile "put the mug on the plate"
  expect error E0201 at "the plate"
}
test "ambiguous, but expected elsewhere" {
  compile "put the mug on the plate"
  expect error E0201 at "the mug"
}
test "unexpected" {
  compile "put the mug on the plate"
  expect valid
}
"#;
    let (mut s, l) = load(text);
    let rs = nsvtest::run_tests(&mut s, &l);
    assert!(rs[0].passed(), "{:#?}", rs[0].failures);
    let e = rs[0]
        .diagnostics
        .iter()
        .find(|d| d.code == Code::GroundAmbiguous)
        .unwrap();
    assert_eq!(e.primary.as_ref().unwrap().source, l.source);
    assert_eq!(covered(e, &s.sources), "the plate");
    // `at` must match the words the error points at.
    assert!(!rs[1].passed());
    assert_eq!(rs[1].failures[0].actual, ["E0201 at \"the plate\""]);
    assert_eq!(rs[2].failures[0].kind, FailureKind::NotValid);
}

#[test]
fn unexpected_errors_fail_a_test() {
    let (mut s, l) =
        load("test \"t\" {\n  compile \"juggle the mug\"\n  expect warning W0101\n}\n");
    let r = &nsvtest::run_tests(&mut s, &l)[0];
    let kinds: Vec<FailureKind> = r.failures.iter().map(|f| f.kind).collect();
    assert_eq!(
        kinds,
        [FailureKind::MissingCode, FailureKind::UnexpectedError]
    );
    assert_eq!(r.failures[1].actual, ["E0101 at \"juggle\""]);
}

#[test]
fn an_import_that_cannot_be_read_is_reported_at_the_import() {
    let dir = std::env::temp_dir().join(format!("nsvtest-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = "scene \"missing.bddl\"\ntest \"t\" {\n  compile \"put the mug on the plate\"\n}\n";
    let mut s = Session::new();
    let l = nsvtest::load_text(&mut s, "t.nsv", text, Some(dir.clone()));
    let d = l
        .diagnostics
        .iter()
        .find(|d| d.code == Code::IoRead)
        .expect("E0001");
    assert_eq!(covered(d, &s.sources), "\"missing.bddl\"");
    let r = &nsvtest::run_tests(&mut s, &l)[0];
    assert_eq!(r.failures[0].kind, FailureKind::Setup);
    // An import next to the file is found.
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../tests/libero/libero_goal/put_the_bowl_on_the_plate.bddl"
        ),
        dir.join("missing.bddl"),
    )
    .unwrap();
    let mut s = Session::new();
    let l = nsvtest::load_text(&mut s, "t.nsv", text, Some(dir.clone()));
    assert!(l.imports[0].is_some(), "{:#?}", l.diagnostics);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_module_vocabulary_is_used_by_its_tests() {
    let text = r#"
predicate Shaken(Graspable)
primitive shake(object: Graspable) {
  pre Holding(object) repair pick(object)
  eff Shaken(object)
  goal Shaken(object)
}
verb shake = "shake"
frame shake = shake object
test "t" {
  compile "shake the mug"
  expect ops pick, shake
  expect goal Shaken(porcelain_mug_1)
}
"#;
    let (mut s, l) = load(text);
    assert!(!l.has_errors(), "{:#?}", l.diagnostics);
    let r = &nsvtest::run_tests(&mut s, &l)[0];
    assert!(r.passed(), "{:#?}", r.failures);
}

#[test]
fn a_frame_whose_alternatives_both_fit_is_refused_with_the_candidates() {
    // Two primitives over one object, neither with a precondition the state decides: a
    // clause that may be either is E0405, never a guess.
    let code = "E0405";
    assert_eq!(Code::parse(code), Some(Code::AlternativesUndecided));
    let text = r#"
predicate Tapped(Graspable)
predicate Knocked(Graspable)
primitive tap(object: Graspable) {
  eff Tapped(object)
  goal Tapped(object)
}
primitive knock(object: Graspable) {
  eff Knocked(object)
  goal Knocked(object)
}
verb rap = "rap"
frame tap | knock = rap object
test "t" {
  compile "rap the mug"
  expect error CODE
}
"#
    .replace("CODE", code);
    first_test_passes(&text);
}

#[test]
fn a_frame_alternative_the_state_rules_out_is_not_taken() {
    let text = r#"
predicate Tapped(Graspable)
primitive tap(object: Graspable) {
  pre !Tapped(object)
  eff Tapped(object)
  goal Tapped(object)
}
predicate Untapped(Graspable)
primitive untap(object: Graspable) {
  pre Tapped(object)
  eff !Tapped(object), Untapped(object)
  goal Untapped(object)
}
verb rap = "rap"
frame tap | untap = rap object
test "t" {
  compile "rap the mug"
  expect ops tap
  expect note N0403
}
"#;
    first_test_passes(text);
}

/// Load `text` without diagnostics and run its first test, which must pass.
fn first_test_passes(text: &str) {
    let (mut s, l) = load(text);
    assert!(!l.has_errors(), "{:#?}", l.diagnostics);
    let r = &nsvtest::run_tests(&mut s, &l)[0];
    assert!(r.passed(), "{:#?}", r.failures);
}
