//! `eval --plot`: a PNG with SR and PSCR per suite (left) and SR per task (right).

use super::{EvalReport, SuiteResult};
use nsvla_compiler::diag::{Code, Diagnostic};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The series legend, boxed on white.
fn legend<'a>(chart: &mut Chart<'a, 'a>) -> Result<(), String> {
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|e| e.to_string())
}

/// Draws the report into a PNG at `path`.
pub fn plot(r: &EvalReport, path: &Path) -> Result<(), Diagnostic> {
    let err = |e: String| {
        Diagnostic::new(
            Code::IoWrite,
            format!("cannot draw the plot `{}`: {e}", path.display()),
        )
    };
    let root = BitMapBackend::new(path, (1400, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (left, right) = root.split_horizontally(520);
    suites_chart(r, &left).map_err(err)?;
    tasks_chart(r, &right).map_err(err)?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

fn suites_chart(r: &EvalReport, left: &Area) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let suites: Vec<&SuiteResult> = r.suites.iter().chain(std::iter::once(&r.overall)).collect();
    let n = suites.len();
    let mut chart = ChartBuilder::on(left)
        .caption(
            format!("{}: SR and PSCR per suite", r.agent),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(60)
        .y_label_area_size(44)
        .build_cartesian_2d(-0.5f64..n as f64 - 0.5, 0f64..100f64)
        .map_err(|e| err(&e))?;
    let labels: Vec<String> = suites
        .iter()
        .map(|s| s.suite.replace("libero_", ""))
        .collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            if x.fract().abs() < 1e-6 && *x >= 0.0 {
                labels.get(x.round() as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc("%")
        .draw()
        .map_err(|e| err(&e))?;
    let sr_color = RGBColor(52, 101, 164);
    let pscr_color = RGBColor(237, 142, 45);
    chart
        .draw_series(suites.iter().enumerate().map(|(i, s)| {
            Rectangle::new(
                [(i as f64 - 0.38, 0.0), (i as f64, 100.0 * s.success_rate)],
                sr_color.filled(),
            )
        }))
        .map_err(|e| err(&e))?
        .label("SR")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], sr_color.filled()));
    chart
        .draw_series(suites.iter().enumerate().map(|(i, s)| {
            Rectangle::new(
                [(i as f64, 0.0), (i as f64 + 0.38, 100.0 * s.pscr)],
                pscr_color.filled(),
            )
        }))
        .map_err(|e| err(&e))?
        .label("PSCR")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], pscr_color.filled()));
    legend(&mut chart)?;

    Ok(())
}

fn tasks_chart(r: &EvalReport, right: &Area) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let m = r.tasks.len().max(1);
    let mut tchart = ChartBuilder::on(right)
        .caption(
            format!("SR per task ({} episodes each)", r.episodes_per_task),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(44)
        .build_cartesian_2d(0f64..m as f64, 0f64..100f64)
        .map_err(|e| err(&e))?;
    tchart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc("task (sorted by suite, then name)")
        .y_desc("%")
        .x_labels(0)
        .draw()
        .map_err(|e| err(&e))?;
    let palette = [
        RGBColor(52, 101, 164),
        RGBColor(78, 154, 6),
        RGBColor(204, 0, 0),
        RGBColor(117, 80, 123),
        RGBColor(193, 125, 17),
    ];
    let suite_index = |s: &str| r.suites.iter().position(|x| x.suite == s).unwrap_or(0);
    tchart
        .draw_series(r.tasks.iter().enumerate().map(|(i, t)| {
            let c = palette[suite_index(&t.suite) % palette.len()];
            Rectangle::new(
                [
                    (i as f64 + 0.1, 0.0),
                    (i as f64 + 0.9, (100.0 * t.success_rate).max(0.6)),
                ],
                c.filled(),
            )
        }))
        .map_err(|e| err(&e))?;
    for (k, s) in r.suites.iter().enumerate() {
        let c = palette[k % palette.len()];
        tchart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(|e| err(&e))?
            .label(s.suite.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled()));
    }
    legend(&mut tchart)?;
    Ok(())
}
