//! Throughput of the `.nsv` front end on stdlib and on the spec's examples:
//! `cargo bench -p nsvla-compiler --bench nsv`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nsvla_compiler::diag::SourceId;
use nsvla_compiler::{nsv, stdlib};

fn corpus() -> String {
    let mut s: String = stdlib::FILES.iter().map(|(_, t)| *t).collect::<Vec<_>>().join("\n");
    s.push('\n');
    s.push_str(include_str!("../tests/nsv/spec_examples.nsv"));
    s
}

fn bench(c: &mut Criterion) {
    let text = corpus();
    let mut g = c.benchmark_group("nsv");
    g.throughput(Throughput::Bytes(text.len() as u64));
    g.bench_function("parse", |b| b.iter(|| nsv::parse(&text, SourceId(0))));
    let (file, _) = nsv::parse(&text, SourceId(0));
    g.bench_function("lower", |b| b.iter(|| nsv::lower(&file, SourceId(0))));
    g.bench_function("parse+lower+check", |b| {
        b.iter(|| {
            let (f, _) = nsv::parse(&text, SourceId(0));
            let (m, _) = nsv::lower(&f, SourceId(0));
            nsv::decl::check_against(&m, &stdlib::get().vocab)
        })
    });
    g.bench_function("format", |b| b.iter(|| nsv::fmt::format(&text)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
