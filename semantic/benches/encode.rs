//! Cost of the sentence encoder per phrase, on the phrases the semantic route embeds (short
//! noun phrases and referent descriptions).
//!
//! One core, release:
//! `RAYON_NUM_THREADS=1 taskset -c 0 cargo bench -p nsvla-semantic --bench encode`
//! (`$NSVLA_MODEL_DIR` or `models/all-minilm-l6-v2`; without the model the bench says so
//! and measures nothing). `single` embeds one phrase per call; `batch_16` sixteen phrases in
//! one padded batch (criterion reports time per batch and phrases per second); `load` is
//! reading the model from disk.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nsvla_semantic::{model_dir, Encoder, DEFAULT_MODEL_DIR};
use std::path::PathBuf;

const PHRASES: [&str; 16] = [
    "the cooker",
    "the wicker container",
    "the ceramic cup",
    "the white one with a handle",
    "the box of cream cheese",
    "the black bowl",
    "the thing you fry eggs in",
    "the bottle of wine",
    "the small dish",
    "the red block",
    "the sliding door cabinet",
    "the light bulb",
    "the ketchup bottle",
    "the caddy on the desk",
    "the moka pot",
    "the top drawer of the wooden cabinet",
];

fn bench(c: &mut Criterion) {
    let dir = model_dir(
        &PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).join(DEFAULT_MODEL_DIR),
    );
    let enc = match Encoder::load(&dir) {
        Ok(e) => e,
        Err(err) => {
            eprintln!("skipped: the sentence encoder is not set up ({err})");
            return;
        }
    };
    let mut g = c.benchmark_group("encode");
    g.throughput(Throughput::Elements(1));
    let mut i = 0;
    g.bench_function("single", |b| {
        b.iter(|| {
            i = (i + 1) % PHRASES.len();
            enc.encode_one(PHRASES[i]).unwrap()
        })
    });
    g.throughput(Throughput::Elements(PHRASES.len() as u64));
    g.bench_function("batch_16", |b| b.iter(|| enc.encode(&PHRASES).unwrap()));
    g.finish();

    let mut g = c.benchmark_group("model");
    g.sample_size(10);
    g.bench_function("load", |b| b.iter(|| Encoder::load(&dir).unwrap()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
