//! `nsvlac bench compile`: compiler throughput (parse + lower + ground + check + IR) over a
//! directory of task files, each instruction against its own scene, on one thread.
//!
//! Two figures: *cold*, where every compilation also prepares its scene (as one
//! `nsvlac compile` does), and *prepared*, where each scene is prepared once and many
//! instructions are compiled in it (`Session::compile_in`). Both are reported in wall time
//! and in the thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`), which other processes on a
//! shared machine disturb less. The criterion bench `cargo bench -p nsvla-compiler --bench
//! compile` measures the same loops.

use super::bench::{print_benchmark, Benchmark};
use super::{fail_with, Exit, Format};
use nsvla_compiler::diag::{Code, Diagnostic, Sources};
use nsvla_compiler::driver::Session;
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct CompileArgs {
    /// Directory of .bddl task files (searched recursively); each file's `(:language)` is
    /// compiled against its own scene
    #[arg(long, default_value = "tests/libero")]
    pub suite: PathBuf,
    /// Timed passes over all instructions (per figure)
    #[arg(long, default_value_t = 200)]
    pub passes: u32,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

fn thread_cpu() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant the kernel knows.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return Duration::ZERO;
    }
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// Wall and CPU seconds of `passes` runs of `f`.
fn timed(passes: u32, mut f: impl FnMut()) -> (f64, f64) {
    let (w0, c0) = (Instant::now(), thread_cpu());
    for _ in 0..passes {
        f();
    }
    (
        w0.elapsed().as_secs_f64(),
        thread_cpu().saturating_sub(c0).as_secs_f64(),
    )
}

pub fn compile(a: CompileArgs) -> Exit {
    let mut session = Session::new();
    let mut tasks = Vec::new();
    for path in nsvla_compiler::devset::task_files(&a.suite) {
        let (scene, diags) = session.load_scene(&path);
        let Some(scene) = scene else {
            return fail_with::<Benchmark>(&diags, &session.sources, a.format);
        };
        if let Some(text) = scene.language.clone() {
            tasks.push((text, scene));
        }
    }
    if tasks.is_empty() {
        let d = Diagnostic::new(
            Code::Usage,
            format!(
                "no task file with an instruction under `{}`",
                a.suite.display()
            ),
        );
        return fail_with::<Benchmark>(std::slice::from_ref(&d), &Sources::new(), a.format);
    }
    let base = session.sources.len();
    let passes = a.passes.max(1);
    let mut failed = 0usize;
    let mut cold = || {
        for (text, scene) in &tasks {
            let out = session.compile(text, scene);
            failed += usize::from(out.plan.is_none());
            session.sources.truncate(base);
        }
    };
    cold(); // warm-up
    let (cold_wall, cold_cpu) = timed(passes, &mut cold);
    let prepared: Vec<_> = tasks.iter().map(|(_, s)| session.prepare(s)).collect();
    let mut warm = || {
        for ((text, _), p) in tasks.iter().zip(&prepared) {
            let out = session.compile_in(text, p);
            failed += usize::from(out.plan.is_none());
            session.sources.truncate(base);
        }
    };
    warm();
    let (warm_wall, warm_cpu) = timed(passes, &mut warm);
    let (prep_wall, prep_cpu) = timed(passes, || {
        for (_, s) in &tasks {
            std::hint::black_box(session.prepare(s));
        }
    });
    let n = (tasks.len() as u64 * passes as u64) as f64;
    let figure = |wall: f64, cpu: f64| {
        serde_json::json!({
            "per_s_wall": n / wall, "per_s_cpu": n / cpu,
            "us_each_wall": wall / n * 1e6, "us_each_cpu": cpu / n * 1e6,
        })
    };
    let report = serde_json::json!({
        "instructions": tasks.len(),
        "passes": passes,
        "failed_compilations": failed,
        "debug_build": cfg!(debug_assertions),
        "cold": figure(cold_wall, cold_cpu),
        "prepared": figure(warm_wall, warm_cpu),
        "prepare_scene": figure(prep_wall, prep_cpu),
    });
    match a.format {
        Format::Json => print_benchmark("compile", &report),
        Format::Text => {
            println!(
                "{} instructions x {} passes, one thread{}",
                tasks.len(),
                passes,
                if cfg!(debug_assertions) {
                    " [debug build: use --release]"
                } else {
                    ""
                }
            );
            for (k, what) in [
                ("cold", "compile (scene prepared each time)"),
                ("prepared", "compile_in (scene prepared once)"),
                ("prepare_scene", "prepare a scene"),
            ] {
                let r = &report[k];
                let f = |key: &str| r[key].as_f64().unwrap_or(0.0);
                println!(
                    "{what:<38} {:>9.0}/s wall {:>9.0}/s cpu   {:>7.2} us each (cpu)",
                    f("per_s_wall"),
                    f("per_s_cpu"),
                    f("us_each_cpu")
                );
            }
            if failed > 0 {
                println!("{failed} compilations produced no plan");
            }
        }
    }
    Exit::Ok
}
