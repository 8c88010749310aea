use nsvla_compiler::diag::Sources;
use nsvla_compiler::scene::bddl;
use nsvla_runtime::episode::{horizon_for_suite, run_episode, NoObserver};
use nsvla_runtime::expert::ScriptedExpert;
use nsvla_runtime::sim::{SimConfig, World};
fn main() {
    let dir = std::env::args().nth(1).unwrap();
    let seeds: u64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(5);
    let filter = std::env::args().nth(3).unwrap_or_default();
    let mut files: Vec<_> = glob(&dir);
    files.retain(|f| f.contains(&filter));
    files.sort();
    let cfg = SimConfig::default().with_overrides(&std::env::var("SIM").unwrap_or_default()).unwrap();
    let t0 = std::time::Instant::now();
    let total_steps = std::sync::atomic::AtomicU64::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                if k >= files.len() { break; }
                let f = &files[k];
                let suite = std::path::Path::new(f).parent().unwrap().file_name().unwrap().to_string_lossy().to_string();
                let mut sources = Sources::new();
                let (scene, _) = bddl::load(std::path::Path::new(f), &mut sources);
                let scene = scene.unwrap();
                let plan = nsvla_runtime::goalplan::plan_for_goal(&scene);
                let mut ok = 0; let mut fails = Vec::new(); let mut pscr = 0.0;
                for seed in 0..seeds {
                    match World::new(&scene, seed, cfg) {
                        Err(d) => fails.push(format!("s{seed}:build:{}", d.message)),
                        Ok(mut w) => {
                            let mut ex = ScriptedExpert::new(&scene);
                            let r = run_episode(&mut w, &plan, &mut ex, horizon_for_suite(&suite), &mut NoObserver);
                            total_steps.fetch_add(r.steps as u64, std::sync::atomic::Ordering::SeqCst);
                            pscr += r.pscr;
                            if r.success { ok += 1 } else { fails.push(format!("s{seed}:p{}:{}{}", ex.status.gave_up.map(|g| format!("gaveup{g}")).unwrap_or_default(), ex.status.phase, r.error.map(|e| format!(":ERR {}", e.message)).unwrap_or_default())); }
                        }
                    }
                }
                let name = format!("{}/{}", suite, scene.id);
                println!("{:3}/{:3} pscr {:.2} {:.70} {}", ok, seeds, pscr / seeds as f64, name, fails.join(" "));
                results.lock().unwrap().push((name, ok));
            });
        }
    });
    let r = results.lock().unwrap();
    let tot: u64 = r.iter().map(|x| x.1).sum();
    println!("TOTAL {}/{} tasks>=90%: {}/{}  wall {:.1}s steps {}", tot, seeds * r.len() as u64, r.iter().filter(|x| x.1 as f64 >= 0.9 * seeds as f64).count(), r.len(), t0.elapsed().as_secs_f64(), total_steps.load(std::sync::atomic::Ordering::SeqCst));
}
fn glob(dir: &str) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() { out.extend(glob(p.to_str().unwrap())); } else if p.extension().map(|x| x == "bddl").unwrap_or(false) { out.push(p.to_string_lossy().to_string()); }
    }
    out
}
