//! The whole pipeline (parse + lower + ground + check + IR) over the 40 LIBERO development
//! instructions, each against its own scene, on one thread.
//!
//! `cargo bench -p nsvla-compiler --bench compile` prints time per 40 instructions;
//! instructions per second = 40 / time. Scenes are imported once, outside the timed loop;
//! `compile_in_40_libero_prepared` also prepares them once (see `driver::PreparedScene`).

use criterion::measurement::Measurement;
use criterion::{Criterion, Throughput};
use nsvla_compiler::driver::Session;
use std::path::Path;

mod support;

/// The allocator `nsvlac` uses (src/main.rs), so that the figure is the tool's.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn tasks() -> (Session, Vec<(String, nsvla_compiler::scene::Scene)>) {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/libero"));
    let mut session = Session::new();
    let mut out = Vec::new();
    for path in nsvla_compiler::devset::task_files(dir) {
        let (scene, _) = session.load_scene(&path);
        let scene = scene.expect("development scenes load");
        out.push((
            scene.language.clone().expect("task files have a language"),
            scene,
        ));
    }
    (session, out)
}

fn bench<M: Measurement + 'static>(c: &mut Criterion<M>, group: &str) {
    let (mut session, tasks) = tasks();
    assert_eq!(tasks.len(), 40);
    let base = session.sources.len();
    let mut g = c.benchmark_group(group);
    g.throughput(Throughput::Elements(tasks.len() as u64));
    // Cold: every compilation also prepares its scene (grounding's index of referents,
    // the names' types, the checker's initial state), as `nsvlac compile` does once.
    g.bench_function("compile_40_libero", |b| {
        b.iter(|| {
            for (text, scene) in &tasks {
                let out = session.compile(text, scene);
                assert!(out.plan.is_some());
                session.sources.truncate(base);
            }
        })
    });
    // Prepared: scenes are prepared once, outside the timed loop (a server compiling many
    // instructions in one scene); each iteration parses, lowers, grounds, checks and
    // emits the IR of all 40 instructions.
    let prepared: Vec<_> = tasks.iter().map(|(_, s)| session.prepare(s)).collect();
    g.bench_function("compile_in_40_libero_prepared", |b| {
        b.iter(|| {
            for ((text, _), p) in tasks.iter().zip(&prepared) {
                let out = session.compile_in(text, p);
                assert!(out.plan.is_some());
                session.sources.truncate(base);
            }
        })
    });
    g.bench_function("prepare_40_libero_scenes", |b| {
        b.iter(|| {
            for (_, scene) in &tasks {
                criterion::black_box(session.prepare(scene));
            }
        })
    });
    g.finish();
}

// `pipeline-cpu`: the same in the benchmark thread's CPU time, which other processes on a
// shared machine disturb less.
support::wall_and_cpu_main!(bench, "pipeline", "pipeline-cpu");
