use nsvla_compiler::diag::Sources;
use nsvla_compiler::scene::bddl;
use nsvla_runtime::control::Decision;
use nsvla_runtime::episode::{run_episode, Observer};
use nsvla_runtime::expert::ScriptedExpert;
use nsvla_runtime::obs::{Action, Observation};
use nsvla_runtime::render::{self, Camera};
use nsvla_runtime::sim::{SimConfig, World};

struct Log { every: u32, verbose: bool, last_ptr: usize, watch: Option<String> }
impl Observer for Log {
    fn record(&mut self, obs: &Observation, d: &Decision, _e: &Action) {
        if self.verbose && (obs.step % self.every == 0 || d.pointer != self.last_ptr) {
            println!("step {:3} ptr {} tcp [{:.3} {:.3} {:.3}] grip {:.4} act {:?}", obs.step, d.pointer, obs.proprio.ee_pos[0], obs.proprio.ee_pos[1], obs.proprio.ee_pos[2], obs.proprio.gripper, d.action.iter().map(|a| (a * 100.0).round() / 100.0).collect::<Vec<_>>());
        }
        if let Some(wn) = &self.watch { if let Some(o) = obs.object(wn) { if self.verbose { println!("      {wn} {:?}", o.pos); } } }
        self.last_ptr = d.pointer;
    }
}

fn main() {
    let path = std::env::args().nth(1).unwrap();
    let seed: u64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(0);
    let horizon: u32 = std::env::args().nth(3).map(|s| s.parse().unwrap()).unwrap_or(400);
    let render_to = std::env::var("RENDER").ok();
    let mut sources = Sources::new();
    let (scene, _) = bddl::load(std::path::Path::new(&path), &mut sources);
    let scene = scene.unwrap();
    let plan = nsvla_runtime::goalplan::plan_for_goal(&scene);
    for s in &plan.steps { println!("plan: {} {:?}", s.op, s.args); }
    let cfg = SimConfig::default().with_overrides(&std::env::var("SIM").unwrap_or_default()).unwrap();
    let mut w = match World::new(&scene, seed, cfg) { Ok(w) => w, Err(d) => { println!("ERR {} {}", d.code, d.message); return; } };
    let mut expert = ScriptedExpert::new(&scene);
    let mut log = Log { every: std::env::var("EVERY").ok().map(|v| v.parse().unwrap()).unwrap_or(10), verbose: std::env::var("V").is_ok(), last_ptr: 0, watch: std::env::var("WATCH").ok() };
    let r = run_episode(&mut w, &plan, &mut expert, horizon, &mut log);
    println!("success {} steps {} pscr {:.2} wall {:.2}s phase {} retries {} gave_up {:?} err {:?}", r.success, r.steps, r.pscr, r.wall_seconds, expert.status.phase, expert.status.retries, expert.status.gave_up, r.error.as_ref().map(|d| d.message.clone()));
    for p in &r.primitives { println!("  {} {} {:?} done={} at {:?}", p.index, p.op, p.condition, p.completed, p.completed_at); }
    for (g, ok) in &r.goal { println!("  goal {g}: {ok}"); }
    let o = w.observe();
    println!("  joints {:?}", o.proprio.joints);
    for i in 0..w.entities.len() { if w.arm_touches(i) { println!("  arm touches {}", w.entities[i].name); } let f = w.finger_contacts(i); if f[0] || f[1] { println!("  fingers {:?} touch {}", f, w.entities[i].name); } }
    for a in scene.goal.iter().flat_map(|a| a.args.iter()) {
        if let Some(ob) = o.object(a) { println!("  final {}: pos {:?} quat {:?} joints {:?}", a, ob.pos, ob.quat, ob.joints); }
    }
    if let Some(dir) = render_to {
        let a = render::render(&w, &Camera::agentview(&w), 256, 256);
        let b = render::render(&w, &Camera::topdown(&w), 256, 256);
        render::contact_sheet(&[a, b], 2).save(std::path::Path::new(&format!("{dir}.png"))).unwrap();
    }
}
