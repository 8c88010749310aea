//! `compiler/CODES.md` is generated from the code registry; keep it current with
//! `cargo run -- explain --list --markdown > compiler/CODES.md`.

#[test]
fn codes_md_is_current() {
    let expected = nsvla_compiler::diag::codes::markdown_table();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/CODES.md");
    let actual = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        actual == expected,
        "compiler/CODES.md is stale: run `cargo run -- explain --list --markdown > compiler/CODES.md`"
    );
}
