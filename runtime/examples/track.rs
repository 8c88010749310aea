use nalgebra::Vector3;
use nsvla_compiler::diag::Sources;
use nsvla_compiler::scene::bddl;
use nsvla_runtime::sim::{SimConfig, World};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mut cfg = SimConfig::default().with_overrides(&std::env::var("SIM").unwrap_or_default()).unwrap();
    let args: Vec<f64> = std::env::args().skip(2).map(|s| s.parse().unwrap()).collect();
    if args.len() >= 2 { for i in 0..4 { cfg.arm.stiffness[i] = args[0]; cfg.arm.damping[i] = args[1]; } }
    if args.len() >= 4 { for i in 4..7 { cfg.arm.stiffness[i] = args[2]; cfg.arm.damping[i] = args[3]; } }
    if args.len() >= 5 { cfg.arm.armature = args[4]; }
    let mut sources = Sources::new();
    let (scene, _) = bddl::load(std::path::Path::new(&path), &mut sources);
    let mut w = World::new(&scene.unwrap(), 0, cfg).unwrap();
    let start = w.tcp().translation.vector;
    // Move down 20 cm at full speed, hold, move sideways, hold.
    let mut maxdev: f64 = 0.0; let mut maxrot: f64 = 0.0;
    let r0 = w.tcp().rotation;
    let seq: Vec<[f32; 7]> = (0..4).map(|_| [0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0]).chain((0..10).map(|_| [0.0; 7])).chain((0..6).map(|_| [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0])).chain((0..10).map(|_| [0.0; 7])).collect();
    let mut expect = start;
    for (k, a) in seq.iter().enumerate() {
        expect += Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64) * 0.05;
        w.step(a).unwrap();
        let p = w.tcp().translation.vector;
        let dev = (p - expect).norm();
        let rot = (w.tcp().rotation * r0.inverse()).angle();
        maxrot = maxrot.max(rot);
        if k >= 4 && k < 14 || k >= 20 { maxdev = maxdev.max(dev); }
        println!("{k:2} dev {:.4} rot {:.4} p {:.4} {:.4} {:.4}", dev, rot, p.x, p.y, p.z);
    }
    println!("max deviation while holding {maxdev:.4} rot {maxrot:.4}");
}
