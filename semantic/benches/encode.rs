//! Cost of the sentence encoder per phrase, on the strings the semantic route embeds: short
//! noun phrases (one per unresolved slot) and referent descriptions (once per category).
//!
//! One core, release:
//! `RAYON_NUM_THREADS=1 taskset -c 0 cargo bench -p nsvla-semantic --bench encode`
//! (`$NSVLA_MODEL_DIR` or `models/all-minilm-l6-v2`; without the model it says so and
//! measures nothing). Prints wall time and process CPU time (all threads: candle-nn runs
//! softmax and layer norm on rayon's pool, so the benchmark thread's own CPU time would miss
//! them). On a shared machine CPU time is the figure to trust; the median of 5 rounds.

use nsvla_semantic::{model_dir, Encoder, DEFAULT_MODEL_DIR};
use std::path::PathBuf;
use std::time::{Duration, Instant};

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

/// Referent descriptions of the length the probe builds (about 60 word pieces).
const DESCRIPTIONS: [&str; 4] = [
    "porcelain mug. A white porcelain mug. mug, cup, coffee mug, coffee cup, tea cup, teacup. white, porcelain. a kind of drinking vessel, vessel, container. with handle and usually cylindrical.",
    "flat stove. A flat electric stove. stove, cooktop, cooking surface, burner, hob, stovetop, range, cooker, kitchen stove. a kind of kitchen appliance, home appliance, appliance. a kitchen appliance used for cooking food.",
    "basket. A basket. basket, bin, hamper, handbasket. a kind of container. a container that is usually woven and has handles.",
    "alphabet soup. A can of alphabet soup. alphabet soup, soup, soup can, can of soup, can, tin, tin can. canned. a kind of soup, container. soup that contains small noodles in the shape of letters of the alphabet.",
];

fn process_cpu() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant the kernel knows.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_PROCESS_CPUTIME_ID)");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// Median over `rounds` of (wall, CPU) milliseconds per item of `f`, which handles `items`.
fn measure(rounds: usize, items: usize, mut f: impl FnMut()) -> (f64, f64) {
    f(); // warm-up
    let mut wall = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..rounds {
        let (w0, c0) = (Instant::now(), process_cpu());
        f();
        wall.push(w0.elapsed().as_secs_f64() * 1e3 / items as f64);
        cpu.push((process_cpu() - c0).as_secs_f64() * 1e3 / items as f64);
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    (median(wall), median(cpu))
}

fn main() {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let dir = model_dir(&root.join(DEFAULT_MODEL_DIR));
    let (w0, c0) = (Instant::now(), process_cpu());
    let enc = match Encoder::load(&dir) {
        Ok(e) => e,
        Err(err) => {
            eprintln!("skipped: the sentence encoder is not set up ({err})");
            return;
        }
    };
    let load = (w0.elapsed(), process_cpu() - c0);
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "all".into());
    println!("RAYON_NUM_THREADS={threads}");
    println!(
        "load the model              wall {:>8.1} ms   cpu {:>8.1} ms",
        load.0.as_secs_f64() * 1e3,
        load.1.as_secs_f64() * 1e3
    );
    let rows: [(&str, usize, Box<dyn FnMut()>); 4] = [
        (
            "phrase, one per call",
            PHRASES.len(),
            Box::new(|| {
                for p in PHRASES {
                    criterion::black_box(enc.encode_one(p).unwrap());
                }
            }),
        ),
        (
            "16 phrases in one batch",
            PHRASES.len(),
            Box::new(|| {
                criterion::black_box(enc.encode(&PHRASES).unwrap());
            }),
        ),
        (
            "description, one per call",
            DESCRIPTIONS.len(),
            Box::new(|| {
                for d in DESCRIPTIONS {
                    criterion::black_box(enc.encode_one(d).unwrap());
                }
            }),
        ),
        (
            "4 descriptions in one batch",
            DESCRIPTIONS.len(),
            Box::new(|| {
                criterion::black_box(enc.encode(&DESCRIPTIONS).unwrap());
            }),
        ),
    ];
    for (name, items, mut f) in rows {
        let (wall, cpu) = measure(5, items, &mut f);
        println!("{name:<27} wall {wall:>8.2} ms   cpu {cpu:>8.2} ms   per item");
    }
}
