//! The evaluation report as a text table: SR, PSCR and length per task and per suite, the
//! failure causes per suite, and primitives never seen in training (W0957); the
//! robustness report as one row per perturbation cell and a row per kind.

use super::robust::RobustnessReport;
use super::EvalReport;

/// The report as a text table.
pub fn table(r: &EvalReport) -> String {
    let mut s = format!(
        "agent {}  episodes/task {}  seed {}  wall {:.1}s\n\n",
        r.agent, r.episodes_per_task, r.seed, r.wall_s
    );
    s.push_str(&format!(
        "{:<14} {:<72} {:>6} {:>6} {:>7}\n",
        "suite", "task", "SR%", "PSCR%", "steps"
    ));
    for t in &r.tasks {
        let name: String = t.task.chars().take(72).collect();
        s.push_str(&format!(
            "{:<14} {:<72} {:>6.1} {:>6.1} {:>7.1}{}\n",
            t.suite,
            name,
            100.0 * t.success_rate,
            100.0 * t.pscr,
            t.mean_steps,
            t.compile_error
                .as_ref()
                .map(|_| "  (does not compile)")
                .unwrap_or("")
        ));
    }
    s.push('\n');
    s.push_str(&format!(
        "{:<14} {:>6} {:>9} {:>6} {:>6} {:>7}\n",
        "suite", "tasks", "episodes", "SR%", "PSCR%", "steps"
    ));
    for x in r.suites.iter().chain(std::iter::once(&r.overall)) {
        s.push_str(&format!(
            "{:<14} {:>6} {:>9} {:>6.1} {:>6.1} {:>7.1}\n",
            x.suite,
            x.tasks,
            x.episodes,
            100.0 * x.success_rate,
            100.0 * x.pscr,
            x.mean_steps
        ));
    }
    for x in r.suites.iter().chain(std::iter::once(&r.overall)) {
        if x.causes.is_empty() {
            continue;
        }
        let list: Vec<String> = x.causes.iter().map(|(k, n)| format!("{k} {n}")).collect();
        s.push_str(&format!("\nfailures {:<14} {}", x.suite, list.join(", ")));
    }
    s.push('\n');
    if let Some(e) = &r.execution {
        s.push_str(&format!(
            "(execution: a decision every {} control steps, ensemble {}, pointer every {}, gripper closed above {})\n",
            e.replan_every,
            e.ensemble.map_or("off".to_string(), |k| k.to_string()),
            e.pointer_every,
            e.grip_close_above.map_or("off".to_string(), |g| g.to_string())
        ));
    }
    if r.oracle_pointer {
        s.push_str("(oracle pointer: the pointer advanced on the terminal conditions)\n");
    }
    if !r.unseen_primitives.is_empty() {
        s.push_str(&format!(
            "\nwarning[W0957]: primitives never seen in training: {}\n",
            r.unseen_primitives.join(", ")
        ));
    }
    s
}

fn pct(x: Option<f64>) -> String {
    x.map_or("-".to_string(), |v| format!("{:.1}", 100.0 * v))
}

/// The robustness report as a text table: a row per cell (clean first), then per kind.
pub fn robust_table(r: &RobustnessReport) -> String {
    let mut s = format!(
        "robustness  agent {}  episodes/task {}  seed {}  wall {:.1}s\n\n",
        r.agent, r.episodes_per_task, r.seed, r.wall_s
    );
    s.push_str(&format!(
        "{:<14} {:<36} {:>9} {:>6} {:>6} {:>7} {:>5} {:>5} {:>8} {:>6}\n",
        "perturbation",
        "meaning",
        "episodes",
        "SR%",
        "PSCR%",
        "ratio%",
        "won",
        "lost",
        "refused",
        "simerr"
    ));
    for c in std::iter::once(&r.clean).chain(&r.cells) {
        s.push_str(&format!(
            "{:<14} {:<36} {:>9} {:>6.1} {:>6.1} {:>7} {:>5} {:>5} {:>8} {:>6}\n",
            c.spec,
            c.meaning,
            c.overall.episodes,
            100.0 * c.overall.success_rate,
            100.0 * c.overall.pscr,
            pct(c.ratio),
            c.won,
            c.lost,
            c.refused,
            c.sim_errors
        ));
    }
    s.push('\n');
    s.push_str(&format!(
        "{:<14} {:<8} {:>6} {:>7}\n",
        "kind", "levels", "SR%", "ratio%"
    ));
    for k in &r.kinds {
        let levels: Vec<String> = k.levels.iter().map(|l| l.to_string()).collect();
        s.push_str(&format!(
            "{:<14} {:<8} {:>6.1} {:>7}\n",
            k.kind,
            levels.join(","),
            100.0 * k.success_rate,
            pct(k.ratio)
        ));
    }
    s.push_str(&format!(
        "\nperturbed SR {:.1}% over {} cell(s), clean SR {:.1}%: robustness ratio {}%\n",
        100.0 * r.perturbed_success_rate,
        r.cells.len(),
        100.0 * r.clean.overall.success_rate,
        pct(r.robustness_ratio)
    ));
    s
}
