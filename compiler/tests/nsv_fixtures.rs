//! Snapshot tests of the `.nsv` front end: each fixture in `tests/nsv/` is parsed, lowered
//! and checked against stdlib, and the snapshot shows the source beside the rendered
//! diagnostics (Gleam-style). Review changes with `cargo insta review`, or run with
//! `INSTA_UPDATE=always` and read the diff.

use nsvla_compiler::diag::render::{to_text, TextOptions};
use nsvla_compiler::{nsv, stdlib};
use std::fmt::Write as _;

fn analyse(name: &str, text: &str) -> String {
    let std = stdlib::get();
    let mut sources = std.sources.clone();
    let id = sources.add(name, text);
    let (file, mut diags) = nsv::parse(text, id);
    let (module, d) = nsv::lower(&file, id);
    diags.extend(d);
    diags.extend(nsv::decl::check_against(&module, &std.vocab));
    for d in &diags {
        let p = d
            .primary
            .as_ref()
            .expect("every .nsv diagnostic has a location");
        assert!(
            text.is_char_boundary(p.span.start) && text.is_char_boundary(p.span.end),
            "{d:?}"
        );
        assert!(p.span.end <= text.len(), "{d:?}");
    }
    let mut out = String::from("----- source -----\n");
    for (i, line) in text.lines().enumerate() {
        let _ = writeln!(out, "{:>3} | {line}", i + 1);
    }
    out.push_str("----- diagnostics -----\n");
    if diags.is_empty() {
        out.push_str("(none)\n");
    } else {
        out.push_str(&to_text(&diags, &sources, TextOptions { color: false }));
    }
    out
}

#[test]
fn nsv_fixtures() {
    insta::glob!("nsv/*.nsv", |path| {
        let text = std::fs::read_to_string(path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        insta::assert_snapshot!(analyse(&name, &text));
    });
}

/// Every E07xx/E08xx/W07xx code has a fixture named after it that produces it.
#[test]
fn every_nsv_code_has_a_fixture() {
    use nsvla_compiler::diag::Code;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/nsv");
    for code in Code::ALL {
        let c = code.as_str();
        if !(c[1..].starts_with("07") || c[1..].starts_with("08")) {
            continue;
        }
        let fixture = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .find(|e| {
                e.file_name()
                    .to_string_lossy()
                    .starts_with(&c.to_ascii_lowercase())
            })
            .unwrap_or_else(|| panic!("no fixture for {c} in tests/nsv/"));
        let text = std::fs::read_to_string(fixture.path()).unwrap();
        let out = analyse("f.nsv", &text);
        assert!(
            out.contains(&format!("[{c}]")),
            "fixture {:?} does not produce {c}:\n{out}",
            fixture.path()
        );
    }
}
