//! Snapshot fixtures: each `tests/fixtures/instr/*.txt` holds instructions (one a line, `#`
//! comments); its snapshot shows each with its draft steps and diagnostics.

use super::render::report;

#[test]
fn fixtures() {
    insta::glob!("../fixtures/instr", "*.txt", |path| {
        let src = std::fs::read_to_string(path).expect("fixture");
        let mut out = String::new();
        for line in src.lines() {
            if line.trim().is_empty() || line.starts_with('#') {
                continue;
            }
            // `\s` in a fixture line stands for a space that must be kept at the line's end.
            out.push_str(&report(&line.replace("\\s", " ")));
            out.push('\n');
        }
        insta::assert_snapshot!(out);
    });
}
