//! `mmt compare`'s first-contact figure: for each system, the force the
//! robot measured and the force the local model rendered around the run's
//! first contact, from 0.3 s before the robot's first contact zone to 2 s
//! into it, one panel per system on one time axis (time from the touch).
//! It shows what a table says only as a figure: whether the contact is felt
//! when it is made, a round trip later, or not at all.

use super::{axis_style, err, legend_at, register_font};
use mmt_framework::record::TickRecord;
use mmt_framework::report::RunReport;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Shown before the touch and after it, s.
const BEFORE_S: f64 = 0.3;
const AFTER_S: f64 = 2.0;

const MEASURED: RGBColor = RGBColor(90, 90, 90);
const RENDERED: RGBColor = RGBColor(214, 39, 40);

/// One system's run, as the figure draws it.
pub struct FirstContact<'a> {
    /// The system's name.
    pub name: &'a str,
    pub records: &'a [TickRecord],
    pub report: &'a RunReport,
}

/// The window around a run's first contact: its zone's kind and object,
/// the entry time, and the world axis the measured force moves most along
/// (the contact's normal on a table or a wall).
fn window(run: &FirstContact) -> Option<(String, f64, usize)> {
    let zone = run.report.zones.iter().find(|z| z.zone != "Free")?;
    let inside = |r: &&TickRecord| r.t >= zone.start && r.t <= zone.start + AFTER_S;
    let range = |i: usize| {
        let (lo, hi) = run
            .records
            .iter()
            .filter(inside)
            .map(|r| r.remote.state.wrench.force[i])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
        hi - lo
    };
    let axis = (0..3).max_by(|a, b| range(*a).total_cmp(&range(*b)))?;
    let label = match &zone.object {
        Some(o) => format!("{} ({o})", zone.zone),
        None => zone.zone.clone(),
    };
    Some((label, zone.start, axis))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[FirstContact],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let panels = root.split_evenly((runs.len().max(1), 1));
    for (area, run) in panels.iter().zip(runs) {
        let Some((zone, start, axis)) = window(run) else {
            area.titled(
                &format!("{}: no contact zone", run.name),
                ("sans-serif", 20),
            )
            .map_err(err)?;
            continue;
        };
        let shown: Vec<&TickRecord> = run
            .records
            .iter()
            .filter(|r| r.t >= start - BEFORE_S && r.t <= start + AFTER_S)
            .collect();
        let series = |f: fn(&TickRecord) -> f64| -> Vec<(f64, f64)> {
            shown.iter().map(|r| (r.t - start, f(r))).collect()
        };
        let pick = [
            |r: &TickRecord| r.remote.state.wrench.force[0],
            |r: &TickRecord| r.remote.state.wrench.force[1],
            |r: &TickRecord| r.remote.state.wrench.force[2],
        ][axis];
        let rendered = [
            |r: &TickRecord| r.rendered.force[0],
            |r: &TickRecord| r.rendered.force[1],
            |r: &TickRecord| r.rendered.force[2],
        ][axis];
        let (measured, rendered) = (series(pick), series(rendered));
        let (lo, hi) = measured
            .iter()
            .chain(&rendered)
            .map(|p| p.1)
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
        let (lo, hi) = if lo < hi { (lo, hi) } else { (-1.0, 1.0) };
        let pad = 0.1 * (hi - lo);
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{}: first contact, {zone}", run.name),
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(-BEFORE_S..AFTER_S, (lo - pad)..(hi + pad))
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        axis_style(&mut mesh);
        mesh.x_desc("time from the robot's first contact (s)")
            .y_desc(format!("force {} (N)", ["x", "y", "z"][axis]))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(measured, MEASURED.stroke_width(2)))
            .map_err(err)?
            .label("measured (F/T)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], MEASURED.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(rendered, RENDERED.stroke_width(2)))
            .map_err(err)?
            .label("rendered (local model)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], RENDERED.stroke_width(2)));
        // The touch itself.
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, lo - pad), (0.0, hi + pad)],
                BLACK.mix(0.4).stroke_width(1),
            )))
            .map_err(err)?;
        // A contact's force falls from the free weight to the push: the
        // upper right is where the curves are not.
        legend_at(&mut chart, SeriesLabelPosition::UpperRight)?;
    }
    Ok(())
}

/// Writes `first-contact.svg` and `first-contact.png` into `dir`.
pub fn write_first_contact(dir: &Path, runs: &[FirstContact]) -> Result<Vec<PathBuf>, String> {
    register_font();
    let mut files = Vec::new();
    let height = 60 + 300 * runs.len().max(1) as u32;
    both!(dir, "first-contact", (1400, height), runs, draw, files);
    Ok(files)
}
