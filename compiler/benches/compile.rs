//! The whole pipeline (parse + lower + ground + check + IR) over the 40 LIBERO development
//! instructions, each against its own scene, on one thread.
//!
//! `cargo bench -p nsvla-compiler --bench compile` prints time per 40 instructions;
//! instructions per second = 40 / time. Scenes are imported once, outside the timed loop.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nsvla_compiler::driver::Session;
use std::path::Path;

fn tasks() -> (Session, Vec<(String, nsvla_compiler::scene::Scene)>) {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/libero"));
    let mut session = Session::new();
    let mut out = Vec::new();
    for path in nsvla_compiler::devset::task_files(dir) {
        let (scene, _) = session.load_scene(&path);
        let scene = scene.expect("development scenes load");
        out.push((scene.language.clone().expect("task files have a language"), scene));
    }
    (session, out)
}

fn bench(c: &mut Criterion) {
    let (mut session, tasks) = tasks();
    assert_eq!(tasks.len(), 40);
    let base = session.sources.len();
    let mut g = c.benchmark_group("pipeline");
    g.throughput(Throughput::Elements(tasks.len() as u64));
    g.bench_function("compile_40_libero", |b| {
        b.iter(|| {
            for (text, scene) in &tasks {
                let out = session.compile(text, scene);
                assert!(out.plan.is_some());
                session.sources.truncate(base);
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
