//! Instruction parsing throughput over the 40 LIBERO instructions, single thread.
//!
//! `cargo bench -p nsvla-compiler --bench instr`; criterion reports instructions per second
//! (one element = one instruction), twice: group `instr` in wall-clock time, group
//! `instr-cpu` in the benchmark thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`), which other
//! processes on a shared machine disturb less. The lead extends this file to the full
//! pipeline.

use criterion::measurement::Measurement;
use criterion::{black_box, Criterion, Throughput};
use nsvla_compiler::diag::SourceId;
use nsvla_compiler::instr;

mod support;

/// The `(:language ...)` of every tests/libero/*/*.bddl, sorted by path.
fn libero_instructions() -> Vec<String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/libero");
    let mut files = Vec::new();
    for suite in std::fs::read_dir(&root).expect("tests/libero") {
        let suite = suite.expect("entry").path();
        if suite.is_dir() {
            for f in std::fs::read_dir(&suite).expect("suite") {
                let f = f.expect("entry").path();
                if f.extension().and_then(|e| e.to_str()) == Some("bddl") {
                    files.push(f);
                }
            }
        }
    }
    files.sort();
    files
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(f).expect("bddl");
            let line = text
                .lines()
                .find(|l| l.contains("(:language"))
                .expect("(:language ...)");
            line.trim()
                .trim_start_matches("(:language")
                .trim()
                .trim_end_matches(')')
                .trim()
                .to_string()
        })
        .collect()
}

fn bench<M: Measurement + 'static>(c: &mut Criterion<M>, group: &str) {
    let instructions = libero_instructions();
    assert_eq!(instructions.len(), 40);
    let vocab = &nsvla_compiler::stdlib::get().vocab;
    let parser = instr::Parser::new(&vocab);
    let source = SourceId(0);
    let mut g = c.benchmark_group(group);
    g.throughput(Throughput::Elements(instructions.len() as u64));
    g.bench_function("lex", |b| {
        b.iter(|| {
            for t in &instructions {
                black_box(instr::lexer::lex(black_box(t)));
            }
        })
    });
    g.bench_function("parse", |b| {
        b.iter(|| {
            for t in &instructions {
                black_box(parser.parse(black_box(t), source));
            }
        })
    });
    g.bench_function("parse+lower", |b| {
        b.iter(|| {
            for t in &instructions {
                let (ins, d) = parser.parse(black_box(t), source);
                black_box((parser.lower(&ins, vocab, source), d));
            }
        })
    });
    g.finish();
    c.bench_function(&format!("{group}/Parser::new"), |b| {
        b.iter(|| black_box(instr::Parser::new(&vocab)))
    });
}

support::wall_and_cpu_main!(bench, "instr", "instr-cpu");
