//! Grounding throughput: the 40 LIBERO task instructions, parsed and lowered once, grounded
//! in their scenes (`cargo bench -p nsvla-compiler --bench ground`); and BDDL import of the
//! 40 task files.

use criterion::{criterion_group, criterion_main, Criterion};
use nsvla_compiler::diag::SourceId;
use nsvla_compiler::scene::bddl;
use nsvla_compiler::stdlib;
use nsvla_compiler::{ground, instr};
use std::path::Path;

fn tasks() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/libero");
    let mut out = Vec::new();
    for suite in [
        "libero_10",
        "libero_goal",
        "libero_object",
        "libero_spatial",
    ] {
        let mut files: Vec<_> = std::fs::read_dir(root.join(suite))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        out.extend(files.iter().map(|f| std::fs::read_to_string(f).unwrap()));
    }
    out
}

fn bench(c: &mut Criterion) {
    let std = stdlib::get();
    let texts = tasks();
    assert_eq!(texts.len(), 40);
    c.bench_function("bddl_import_40_tasks", |b| {
        b.iter(|| {
            texts
                .iter()
                .map(|t| bddl::import(t, SourceId(0), "t").0.regions.len())
                .sum::<usize>()
        })
    });
    let parser = instr::Parser::new(&std.vocab);
    let prepared: Vec<_> = texts
        .iter()
        .map(|t| {
            let scene = bddl::import(t, SourceId(0), "t").0;
            let lang = scene.language.clone().unwrap();
            let (ins, _) = parser.parse(&lang, SourceId(1));
            let (drafts, _) = parser.lower(&ins, &std.vocab, SourceId(1));
            (scene, drafts)
        })
        .collect();
    c.bench_function("ground_40_libero_instructions", |b| {
        b.iter(|| {
            prepared
                .iter()
                .map(|(s, d)| {
                    // The scene's index is part of what is measured, as for a cold compile.
                    let index = ground::SceneIndex::new(s, &std.vocab);
                    ground::ground(d, s, &std.vocab, &index, SourceId(1))
                        .0
                        .len()
                })
                .sum::<usize>()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
