use nsvla_compiler::diag::Sources;
use nsvla_compiler::scene::bddl;
use nsvla_runtime::sim::{SimConfig, World};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mut sources = Sources::new();
    let (scene, diags) = bddl::load(std::path::Path::new(&path), &mut sources);
    for d in &diags { eprintln!("{:?} {}", d.code, d.message); }
    let scene = scene.unwrap();
    let t0 = std::time::Instant::now();
    let mut w = match World::new(&scene, 0, SimConfig::default().with_overrides(&std::env::var("SIM").unwrap_or_default()).unwrap()) { Ok(w) => w, Err(d) => { eprintln!("ERR {} {} {:?}", d.code, d.message, d.notes); return; } };
    eprintln!("built in {:?}", t0.elapsed());
    for d in &w.warnings { eprintln!("warn {} {}", d.code, d.message); }
    let o = w.observe();
    println!("tcp {:?} grip {:.4} q {:?}", o.proprio.ee_pos, o.proprio.gripper, o.proprio.joints);
    
    let t0 = std::time::Instant::now();
    let n = 300;
    for k in 0..n { let t = k as f32 * 0.1; let a = [0.3 * t.sin(), 0.3 * (0.7 * t).cos(), 0.2 * (1.3 * t).sin(), 0.0, 0.0, 0.1 * t.sin(), if (k / 20) % 2 == 0 { 1.0 } else { -1.0 }]; if let Err(d) = w.step(&a) { println!("ERR {} {}", d.code, d.message); break; } }
    let el = t0.elapsed();
    eprintln!("{n} control steps in {el:?} = {:.0}/s", n as f64 / el.as_secs_f64());
    let o = w.observe();
    println!("tcp {:?} grip {:.4}", o.proprio.ee_pos, o.proprio.gripper);
    
}
