//! The delay sweep's figure: four panels against one-way delay, one line
//! per system (means over seeds).

use super::{err, legend, register_font};
use crate::commands::sweep::SweepRow;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

type Panel = (&'static str, &'static str, fn(&SweepRow) -> Option<f64>);

const PANELS: [Panel; 4] = [
    ("identification", "right submodel (%)", |r| {
        Some(r.right_percent)
    }),
    ("convergence", "C_t surface (s)", |r| r.convergence_surface),
    ("modelling", "NRMSE surface x (%)", |r| r.nrmse_surface[0]),
    ("stability", "device force rate RMS (N/s)", |r| {
        Some(r.force_rate_rms)
    }),
];

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (rows, systems): (&[SweepRow], &[String]),
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let max_delay = rows.iter().map(|r| r.delay_ms).fold(1.0, f64::max);
    for (area, (title, axis, value)) in root.split_evenly((2, 2)).iter().zip(PANELS) {
        let top = rows.iter().filter_map(value).fold(0.0, f64::max).max(1e-3) * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..max_delay * 1.05, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("one-way delay (ms)")
            .y_desc(axis)
            .draw()
            .map_err(err)?;
        for (i, system) in systems.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| &r.system == system)
                .filter_map(|r| value(r).map(|v| (r.delay_ms, v)))
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                .map_err(err)?
                .label(system.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            chart
                .draw_series(points.iter().map(|p| Circle::new(*p, 4, color.filled())))
                .map_err(err)?;
        }
        legend(&mut chart)?;
    }
    Ok(())
}

/// Writes `sweep.svg` and `sweep.png` into `dir`.
pub fn write_sweep(
    dir: &Path,
    rows: &[SweepRow],
    systems: &[String],
) -> Result<Vec<PathBuf>, String> {
    register_font();
    let mut files = Vec::new();
    both!(dir, "sweep", (1400, 900), (rows, systems), draw, files);
    Ok(files)
}
