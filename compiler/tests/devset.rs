//! The 40 LIBERO development tasks (tests/libero) compile against their own scenes, with the
//! expected op sequences, schema-valid documents and goals containing the files' goals.

use std::path::Path;

#[test]
fn all_development_tasks_pass() {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/libero"));
    let results = nsvla_compiler::devset::run(dir);
    assert_eq!(results.len(), 40, "expected the 40 development tasks");
    assert!(
        results.iter().all(|r| r.expected_ops.is_some()),
        "every task has an expected op sequence"
    );
    let failed: Vec<String> = results
        .iter()
        .filter(|r| !r.passed())
        .map(|r| {
            format!(
                "{}: ops {:?} (expected {:?}), missing goal {:?}, errors {:?}",
                r.task, r.ops, r.expected_ops, r.missing_goal, r.errors
            )
        })
        .collect();
    assert!(failed.is_empty(), "failing tasks:\n{}", failed.join("\n"));
}
