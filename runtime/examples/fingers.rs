use nsvla_compiler::diag::Sources;
use nsvla_compiler::scene::bddl;
use nsvla_runtime::sim::{SimConfig, World};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mut sources = Sources::new();
    let (scene, _) = bddl::load(std::path::Path::new(&path), &mut sources);
    let mut w = World::new(&scene.unwrap(), 0, SimConfig::default().with_overrides(&std::env::var("SIM").unwrap_or_default()).unwrap()).unwrap();
    for g in [-1.0f32, 1.0, 0.0, -1.0] {
        for k in 0..8 {
            w.step(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, g]).unwrap();
            let o = w.finger_openings();
            let l7h = w.hand();
            let f0 = nsvla_runtime::sim::conv::iso(w.bodies()[w.arm.fingers[0]].position());
            let rel = l7h.inverse() * f0;
            println!("g {g} step {k}: {:.4} {:.4} rel rot {:.4} trans {:?}", o[0], o[1], rel.rotation.angle(), rel.translation.vector);
        }
    }
}
