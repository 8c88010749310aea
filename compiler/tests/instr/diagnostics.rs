//! Diagnostics as a machine interface: codes, several errors in one run, fixes that repair
//! the instruction.

use super::render::run;
use nsvla_compiler::diag::render::apply_fixes;

/// Applying the fixes gives an instruction that compiles cleanly to the expected ops.
#[test]
fn fixes_repair_the_instruction() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "plase the mug on the plate",
            "place the mug on the plate",
            &["place_on"],
        ),
        ("Opne the drawer", "Open the drawer", &["open"]),
        (
            "pik up the bowl and put it in the basket",
            "pick up the bowl and put it in the basket",
            &["pick", "place_in"],
        ),
        (
            "put the mug 🙂 on the plate",
            "put the mug  on the plate",
            &["place_on"],
        ),
        ("grabb the bowl", "grab the bowl", &["pick"]),
    ];
    for (text, fixed, ops) in cases {
        let r = run(text);
        assert!(!r.diags.is_empty(), "`{text}` has no diagnostics");
        let repaired = apply_fixes(&r.diags, &r.sources, nsvla_compiler::diag::SourceId(0));
        assert_eq!(&repaired, fixed);
        let again = run(&repaired);
        assert!(again.diags.is_empty(), "`{repaired}`\n{}", again.rendered());
        assert_eq!(again.ops(), *ops, "`{repaired}`");
    }
}

/// No fix is offered when no verb is close enough.
#[test]
fn no_wild_guesses() {
    let r = run("yeet the mug onto the plate");
    assert_eq!(r.codes(), ["E0101"]);
    assert!(r.diags[0].fixes.is_empty());
    assert!(r.diags[0]
        .help
        .as_deref()
        .is_some_and(|h| h.contains("`put`")));
}

/// One run reports each problem and keeps the clauses it understood.
#[test]
fn several_errors_one_run() {
    // "don't close it" beside the clauses that ask for something is a warning (W0103).
    let r = run("plase the mug on the plate, then open the drawer and put the bowl from the drawer, if it is full; don't close it");
    assert_eq!(r.codes(), ["E0101", "E0108", "W0103", "E0110"]);
    assert_eq!(r.ops(), ["open"]);
    assert_eq!(
        r.ins.clauses.len(),
        2,
        "open and put are understood; only put has no frame"
    );
}

#[test]
fn codes_per_problem() {
    let cases: &[(&str, &[&str])] = &[
        ("", &["E0103"]),
        ("please, thank you", &["E0103"]),
        ("the mug and the plate", &["E0102"]),
        ("the mug on the plate", &["N0107"]),
        ("put the mug on", &["E0105"]),
        ("put the mug on the", &["E0106"]),
        ("put the mug on the plate the bowl", &["E0104"]),
        ("never open the drawer", &["E0107"]),
        ("if the drawer is closed, open it", &["E0108"]),
        ("put the mug or the bowl on the plate", &["E0111"]),
        ("put the mug on the plate and", &["E0109"]),
        ("after opening the drawer", &["E0109"]),
        ("put the mug from the plate", &["E0110"]),
        ("put the mug @ on the plate", &["W0101"]),
        ("put the mug down", &[]),
        ("put the mug back on the plate", &["W0102"]),
        (
            "Our guests are arriving soon, put the mug on the plate",
            &["N0101"],
        ),
    ];
    for (text, codes) in cases {
        assert_eq!(
            run(text).codes(),
            *codes,
            "`{text}`\n{}",
            run(text).rendered()
        );
    }
}
