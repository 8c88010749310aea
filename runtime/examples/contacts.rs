use nalgebra::Vector3;
use nsvla_compiler::diag::Sources;
use nsvla_compiler::scene::bddl;
use nsvla_runtime::sim::{SimConfig, World};
fn goto(w: &mut World, p: Vector3<f64>, g: f32, steps: usize) {
    for _ in 0..steps {
        let t = w.tcp();
        let d = (p - t.translation.vector) / 0.05;
        w.step(&[d.x.clamp(-1.0,1.0) as f32, d.y.clamp(-1.0,1.0) as f32, d.z.clamp(-1.0,1.0) as f32, 0.0, 0.0, 0.0, g]).unwrap();
    }
}
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let name = std::env::args().nth(2).unwrap();
    let mut sources = Sources::new();
    let (scene, _) = bddl::load(std::path::Path::new(&path), &mut sources);
    let mut w = World::new(&scene.unwrap(), 0, SimConfig::default().with_overrides(&std::env::var("SIM").unwrap_or_default()).unwrap()).unwrap();
    let i = w.entity_index(&name).unwrap();
    let (lo, hi) = w.aabb(i);
    let c = (lo + hi) / 2.0;
    goto(&mut w, Vector3::new(c.x, c.y, hi.z + 0.1), -1.0, 30);
    goto(&mut w, Vector3::new(c.x, c.y, c.z + 0.006), -1.0, 30);
    goto(&mut w, Vector3::new(c.x, c.y, c.z + 0.006), 1.0, 15);
    for (k, fb) in w.arm.fingers.iter().enumerate() {
        for fc in w.bodies()[*fb].colliders() {
            for cc in w.colliders_of(i) {
                match w.narrow_phase().contact_pair(*fc, cc) {
                    None => println!("finger {k}: no pair"),
                    Some(p) => { println!("finger {k}: active {} manifolds {}", p.has_any_active_contact(), p.manifolds().len());
                        for m in p.manifolds() { println!("   pts {:?}", m.points.iter().map(|p| p.dist).collect::<Vec<_>>()); } }
                }
            }
        }
    }
    for fb in w.arm.fingers.iter() {
        let fc = w.colliders().get(w.bodies()[*fb].colliders()[0]).unwrap();
        for cc in w.colliders_of(i) {
            let c2 = w.colliders().get(cc).unwrap();
            let d = rapier3d::parry::query::distance(fc.position(), fc.shape(), c2.position(), c2.shape()).unwrap();
            let ct = rapier3d::parry::query::contact(fc.position(), fc.shape(), c2.position(), c2.shape(), 0.01).unwrap();
            println!("parry distance {d:?} contact dist {:?}", ct.map(|c| c.dist));
        }
    }
    println!("finger_contacts {:?} contacts_of {:?}", w.finger_contacts(i), w.contacts_of(i));
}
