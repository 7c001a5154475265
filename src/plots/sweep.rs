//! The delay sweep's figure: four panels against one-way delay, one line
//! per system (means over seeds) with its own marker, and error bars from
//! the lowest to the highest seed.

use super::{axis_style, err, legend_at, register_font, MARKERS};
use crate::sweep_table::SweepRow;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// A panel: its title, its axis, the value drawn (a mean over seeds) and
/// the index of its spread in [`SweepRow::ranges`].
type Panel = (&'static str, &'static str, fn(&SweepRow) -> Option<f64>);

// Paired by command: the model's error and selection, not the delay's
// (sweep.md has the same-instant figures too).
const PANELS: [Panel; 4] = [
    ("identification", "right submodel, paired (%)", |r| {
        r.right_percent_paired.or(Some(r.right_percent))
    }),
    ("convergence", "C_t surface (s)", |r| r.convergence_surface),
    ("modelling", "paired NRMSE surface, worst axis (%)", |r| {
        crate::sweep_table::worst(&r.nrmse_surface_paired)
    }),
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
    for (k, (area, (title, axis, value))) in
        root.split_evenly((2, 2)).iter().zip(PANELS).enumerate()
    {
        let top = rows
            .iter()
            .flat_map(|r| value(r).into_iter().chain(r.ranges[k].map(|(_, hi)| hi)))
            .fold(0.0, f64::max)
            .max(1e-3)
            * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..max_delay * 1.05, 0.0..top)
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        axis_style(&mut mesh);
        mesh.x_desc("one-way delay (ms)")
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
            let marker = MARKERS[i % MARKERS.len()];
            chart
                .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                .map_err(err)?
                .label(system.as_str())
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (24, 0)], color.stroke_width(2))
                        + marker.element((12, 0), color)
                });
            // Told apart by marker as well as by colour (a grey print, a
            // reader who does not see the colours).
            chart
                .draw_series(
                    points
                        .iter()
                        .map(|p| EmptyElement::at(*p) + marker.element((0, 0), color)),
                )
                .map_err(err)?;
            let bars = rows.iter().filter(|r| &r.system == system).filter_map(|r| {
                r.ranges[k]
                    .filter(|(lo, hi)| hi > lo)
                    .map(|(lo, hi)| (r.delay_ms, lo, hi))
            });
            chart
                .draw_series(bars.map(|(x, lo, hi)| {
                    ErrorBar::new_vertical(x, lo, (lo + hi) / 2.0, hi, color.stroke_width(1), 8)
                }))
                .map_err(err)?;
        }
        // Once, where the right-submodel lines (near 100 %) leave room.
        if k == 0 {
            legend_at(&mut chart, SeriesLabelPosition::LowerRight)?;
        }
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
