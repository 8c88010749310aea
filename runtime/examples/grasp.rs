use nalgebra::Vector3;
use nsvla_compiler::diag::Sources;
use nsvla_compiler::scene::bddl;
use nsvla_runtime::sim::{SimConfig, World};
fn goto(w: &mut World, p: Vector3<f64>, g: f32, steps: usize) {
    for _ in 0..steps {
        let t = w.tcp();
        let d = (p - t.translation.vector) / 0.05;
        let a = [d.x.clamp(-1.0,1.0) as f32, d.y.clamp(-1.0,1.0) as f32, d.z.clamp(-1.0,1.0) as f32, 0.0, 0.0, 0.0, g];
        w.step(&a).unwrap();
    }
}
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let name = std::env::args().nth(2).unwrap();
    let dz: f64 = std::env::args().nth(3).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let mut sources = Sources::new();
    let (scene, _) = bddl::load(std::path::Path::new(&path), &mut sources);
    let mut w = World::new(&scene.unwrap(), 0, SimConfig::default().with_overrides(&std::env::var("SIM").unwrap_or_default()).unwrap()).unwrap();
    let i = w.entity_index(&name).unwrap();
    let (lo, hi) = w.aabb(i);
    let c = (lo + hi) / 2.0;
    println!("object aabb {lo:?} {hi:?}");
    let above = Vector3::new(c.x, c.y, hi.z + 0.10);
    goto(&mut w, above, -1.0, 30);
    println!("above: tcp {:?} err {:.4}", w.tcp().translation.vector, (w.tcp().translation.vector - above).norm());
    let grasp = Vector3::new(c.x, c.y, c.z + dz);
    goto(&mut w, grasp, -1.0, 30);
    println!("grasp: tcp {:?} err {:.4}", w.tcp().translation.vector, (w.tcp().translation.vector - grasp).norm());
    for k in 0..15 { goto(&mut w, grasp, 1.0, 1); let o = w.finger_openings();
        let l7 = w.hand();
        let tilt: Vec<f64> = (0..2).map(|f| (l7.inverse() * nsvla_runtime::sim::conv::iso(w.bodies()[w.arm.fingers[f]].position())).rotation.angle()).collect();
        println!("  close {k}: open {:.4} {:.4} tilt {:.3} {:.3} obj {:.4?} yaw {:.3}", o[0], o[1], tilt[0], tilt[1], w.pose(i).translation.vector.as_slice(), w.pose(i).rotation.euler_angles().2); }
    {
        use nsvla_runtime::render::{self, Camera};
        let t = w.tcp().translation.vector;
        let c1 = Camera { eye: t + Vector3::new(0.25, 0.0, 0.05), target: t, up: Vector3::z(), fovy: 0.5 };
        let c2 = Camera { eye: t + Vector3::new(0.0, 0.25, 0.05), target: t, up: Vector3::z(), fovy: 0.5 };
        let c3 = Camera { eye: t + Vector3::new(0.0, 0.0, 0.4), target: t, up: -Vector3::x(), fovy: 0.5 };
        let imgs: Vec<_> = [c1, c2, c3].iter().map(|c| render::render(&w, c, 200, 200)).collect();
        render::contact_sheet(&imgs, 3).save(std::path::Path::new("/tmp/grasp.png")).unwrap();
    }
    println!("closed: opening {:.4} fingers {:?}", w.gripper_opening(), w.finger_contacts(i));
    let p0 = w.pose(i).translation.vector - w.tcp().translation.vector;
    let lift = grasp + Vector3::new(0.0, 0.0, 0.20);
    for k in 0..40 { goto(&mut w, lift, 1.0, 1); if k < 10 { let o = w.finger_openings(); println!("  lift {k}: open {:.4} {:.4} tcp {:?} obj {:?}", o[0], o[1], w.tcp().translation.vector, w.pose(i).translation.vector); } }
    let p1 = w.pose(i).translation.vector - w.tcp().translation.vector;
    println!("lifted: tcp {:?} obj {:?} slip {:.4} m fingers {:?}", w.tcp().translation.vector, w.pose(i).translation.vector, (p1 - p0).norm(), w.finger_contacts(i));
    // Carry sideways fast.
    let side = lift + Vector3::new(-0.1, 0.2, 0.0);
    goto(&mut w, side, 1.0, 30);
    let p2 = w.pose(i).translation.vector - w.tcp().translation.vector;
    println!("carried: slip {:.4} m", (p2 - p0).norm());
}
