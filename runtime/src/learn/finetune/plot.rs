//! `--plot`: rollout success rate and the KL of each factor to the BC anchor per
//! iteration (the paper's Figure "RL stage"), for one run or several side by side
//! (the hierarchical run and the flat baseline).

use super::LogLine;
use nsvla_compiler::diag::{Code, Diagnostic};
use std::path::Path;

/// Draws SR (left) and KL (right, log scale) against the iteration for each named run.
pub fn plot(runs: &[(String, Vec<LogLine>)], path: &Path) -> Result<(), Diagnostic> {
    use plotters::prelude::*;
    let err = |e: String| {
        Diagnostic::new(
            Code::IoWrite,
            format!("cannot draw the plot `{}`: {e}", path.display()),
        )
    };
    let root = BitMapBackend::new(path, (1200, 460)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (left, right) = root.split_horizontally(600);
    let iters = runs.iter().map(|(_, l)| l.len()).max().unwrap_or(1).max(2);
    let palette = [
        RGBColor(52, 101, 164),
        RGBColor(204, 0, 0),
        RGBColor(78, 154, 6),
        RGBColor(117, 80, 123),
    ];
    let mut sr = ChartBuilder::on(&left)
        .caption("rollout success rate", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(0f64..(iters - 1) as f64, 0f64..1f64)
        .map_err(|e| err(e.to_string()))?;
    sr.configure_mesh()
        .x_desc("iteration")
        .y_desc("SR")
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, (name, log)) in runs.iter().enumerate() {
        let c = palette[k % palette.len()];
        sr.draw_series(LineSeries::new(
            log.iter().map(|l| (l.iteration as f64, l.sr)),
            c.stroke_width(2),
        ))
        .map_err(|e| err(e.to_string()))?
        .label(name.clone())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
    }
    sr.configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let kls: Vec<f64> = runs
        .iter()
        .flat_map(|(_, l)| l.iter().flat_map(|x| [x.kl_pointer, x.kl_solver]))
        .filter(|v| *v > 0.0 && v.is_finite())
        .collect();
    let lo = kls.iter().copied().fold(1e-3, f64::min).max(1e-8);
    let hi = kls.iter().copied().fold(1e-1, f64::max);
    let mut kl = ChartBuilder::on(&right)
        .caption(
            "KL to the BC anchor (solid: pointer, dashed: solver per dim)",
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..(iters - 1) as f64, (lo..hi).log_scale())
        .map_err(|e| err(e.to_string()))?;
    kl.configure_mesh()
        .x_desc("iteration")
        .y_desc("KL")
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, (_, log)) in runs.iter().enumerate() {
        let c = palette[k % palette.len()];
        kl.draw_series(LineSeries::new(
            log.iter()
                .map(|l| (l.iteration as f64, l.kl_pointer.max(lo))),
            c.stroke_width(2),
        ))
        .map_err(|e| err(e.to_string()))?;
        kl.draw_series(DashedLineSeries::new(
            log.iter()
                .map(|l| (l.iteration as f64, l.kl_solver.max(lo))),
            6,
            4,
            c.stroke_width(1),
        ))
        .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
