//! A stand-in for the compiler, used until `nsvla_compiler::driver` lands: derive a plan IR
//! from a task's goal atoms with a few rules (open closed containers first, turn things
//! on, pick-and-place each `On`/`In` atom, close last; "push ..." instructions push).
//!
//! It exists so that the simulator and the expert can be tested on LIBERO task files
//! before the real pipeline is available; it is not a planner and is to be removed once
//! the compile driver produces these plans.

use nsvla_compiler::ir::{Plan, Step, VERSION};
use nsvla_compiler::scene::model::{Atom, Scene};

fn step(op: &str, args: &[(&str, &str)], effects: Vec<String>) -> Step {
    let mut m = serde_json::Map::new();
    for (k, v) in args {
        m.insert((*k).to_string(), serde_json::Value::String((*v).to_string()));
    }
    Step { op: op.to_string(), args: m, span: None, pre: vec![], effects, inserted: None }
}

fn is(a: &Atom, p: &str) -> bool {
    a.pred.eq_ignore_ascii_case(p)
}

/// A plan reaching `scene.goal`.
pub fn plan_for_goal(scene: &Scene) -> Plan {
    let instruction = scene.language.clone().unwrap_or_default();
    let push = instruction.trim().to_ascii_lowercase().starts_with("push");
    let mut steps = Vec::new();
    let init_open = |x: &str| scene.init.iter().any(|a| is(a, "Open") && a.args.first().map(String::as_str) == Some(x));
    // Open what must be open to put things in.
    for g in &scene.goal {
        if is(g, "Open") {
            steps.push(step("open", &[("object", &g.args[0])], vec![format!("Open({})", g.args[0]), format!("!Close({})", g.args[0])]));
        }
        if is(g, "In") && g.args.len() == 2 {
            let c = &g.args[1];
            let drawer = scene.region(c).is_some_and(|r| r.local.ends_with("_region") && ["top_region", "middle_region", "bottom_region"].contains(&r.local.as_str()));
            if drawer && !init_open(c) && !steps.iter().any(|s: &Step| s.op == "open" && s.arg("object") == Some(c.as_str())) {
                steps.push(step("open", &[("object", c)], vec![format!("Open({c})"), format!("!Close({c})")]));
            }
        }
    }
    for g in &scene.goal {
        if is(g, "Turnon") {
            steps.push(step("turn_on", &[("object", &g.args[0])], vec![format!("Turnon({})", g.args[0]), format!("!Turnoff({})", g.args[0])]));
        }
        if is(g, "Turnoff") {
            steps.push(step("turn_off", &[("object", &g.args[0])], vec![format!("Turnoff({})", g.args[0]), format!("!Turnon({})", g.args[0])]));
        }
    }
    for g in &scene.goal {
        if (is(g, "On") || is(g, "In")) && g.args.len() == 2 {
            let (x, y) = (&g.args[0], &g.args[1]);
            if push && is(g, "On") {
                steps.push(step("push_to", &[("object", x), ("target", y)], vec![format!("On({x}, {y})")]));
                continue;
            }
            steps.push(step("pick", &[("object", x)], vec!["!HandEmpty()".into(), format!("Holding({x})")]));
            let (op, key, pred) = if is(g, "In") { ("place_in", "container", "In") } else { ("place_on", "support", "On") };
            steps.push(step(op, &[("object", x), (key, y)], vec![format!("!Holding({x})"), "HandEmpty()".into(), format!("{pred}({x}, {y})")]));
        }
    }
    for g in &scene.goal {
        if is(g, "Close") {
            steps.push(step("close", &[("object", &g.args[0])], vec![format!("Close({})", g.args[0]), format!("!Open({})", g.args[0])]));
        }
    }
    Plan {
        version: VERSION.to_string(),
        instruction,
        scene: scene.id.clone(),
        steps,
        goal: scene.goal.iter().map(|a| a.to_string()).collect(),
        goal_from_scene: vec![],
        diagnostics: vec![],
    }
}
