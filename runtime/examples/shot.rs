use nsvla_compiler::diag::Sources;
use nsvla_compiler::scene::bddl;
use nsvla_runtime::render::{self, Camera};
use nsvla_runtime::sim::{SimConfig, World};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let out = std::env::args().nth(2).unwrap_or("/tmp/shot".into());
    let seed: u64 = std::env::args().nth(3).map(|s| s.parse().unwrap()).unwrap_or(0);
    let mut sources = Sources::new();
    let (scene, _) = bddl::load(std::path::Path::new(&path), &mut sources);
    let mut w = World::new(&scene.unwrap(), seed, SimConfig::default()).unwrap();
    for _ in 0..20 { w.step(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0]).unwrap(); }
    let t0 = std::time::Instant::now();
    let a = render::render(&w, &Camera::agentview(&w), 256, 256);
    eprintln!("render {:?}", t0.elapsed());
    let b = render::render(&w, &Camera::topdown(&w), 256, 256);
    render::contact_sheet(&[a, b], 2).save(std::path::Path::new(&format!("{out}.png"))).unwrap();
    let o = w.observe();
    println!("tcp {:?} grip {:.4}", o.proprio.ee_pos, o.proprio.gripper);
    for ob in &o.objects { println!("{:28} {:?} j{:?}", ob.name, ob.pos, ob.joints); }
}
