//! The map learned from touch against the world (`learned-map.png`/`.svg`):
//! a top view (world x, y) and a side view (world x, z) of the object-centre
//! geometry the map holds, the truth in grey, the learned map in colour,
//! the robot's path faint beneath.

use super::{axis_style, err, legend, register_font};
use mmt_framework::geometry::{Cavity, Geometry, Plane};
use mmt_framework::plugin::MapObject;
use mmt_framework::record::TickRecord;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// What the map figure draws.
pub struct MapPlot<'a> {
    /// The run's name.
    pub name: &'a str,
    /// The world's objects as a given map holds them (the truth).
    pub truth: &'a [MapObject],
    /// The map learned.
    pub learned: &'a [MapObject],
    /// The run's records (for the robot's path).
    pub records: &'a [TickRecord],
}

/// A view: which two world axes it shows.
#[derive(Clone, Copy)]
enum View {
    Top,
    Side,
}

impl View {
    fn axes(self) -> (usize, usize) {
        match self {
            View::Top => (0, 1),
            View::Side => (0, 2),
        }
    }
}

/// A rectangle's corners in its own axes, closed.
const CORNERS: [(f64, f64); 5] = [
    (-1.0, -1.0),
    (1.0, -1.0),
    (1.0, 1.0),
    (-1.0, 1.0),
    (-1.0, -1.0),
];

/// The outline of a map object in `view`, as closed polylines, m.
fn outline(g: &Geometry, view: View) -> Vec<Vec<(f64, f64)>> {
    let (a, b) = view.axes();
    match g {
        Geometry::Plane(p) => vec![plane_outline(p, a, b)],
        Geometry::Cavity(c) => vec![cavity_outline(c, view)],
        Geometry::Free => Vec::new(),
    }
}

fn plane_outline(p: &Plane, a: usize, b: usize) -> Vec<(f64, f64)> {
    let (t, s) = (p.tangent, p.bitangent());
    let (hx, hy) = (p.half_extents.x, p.half_extents.y);
    CORNERS
        .iter()
        .map(|(u, v)| {
            let c = p.origin + t * (u * hx) + s * (v * hy);
            (c[a], c[b])
        })
        .collect()
}

/// The space the object's centre can occupy in the pocket: its column
/// seen from above, its depth from the side.
fn cavity_outline(c: &Cavity, view: View) -> Vec<(f64, f64)> {
    match view {
        View::Top => CORNERS
            .iter()
            .map(|(u, v)| {
                let d = c.to_world(&mmt_framework::signals::Vec3::new(
                    u * c.clearance.x,
                    v * c.clearance.y,
                    0.0,
                ));
                (c.centre.x + d.x, c.centre.y + d.y)
            })
            .collect(),
        View::Side => {
            // The pocket's extent along world x, whatever its yaw.
            let (s, co) = c.yaw.sin_cos();
            let reach = c.clearance.x * co.abs() + c.clearance.y * s.abs();
            let (x0, x1) = (c.centre.x - reach, c.centre.x + reach);
            vec![
                (x0, c.floor),
                (x1, c.floor),
                (x1, c.top),
                (x0, c.top),
                (x0, c.floor),
            ]
        }
    }
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    m: &MapPlot,
    view: View,
) -> Result<(), String> {
    let (a, b) = view.axes();
    let path: Vec<(f64, f64)> = m
        .records
        .iter()
        .step_by(20)
        .map(|r| {
            let p = r.remote.state.position;
            (p[a], p[b])
        })
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let shapes: Vec<(bool, Vec<(f64, f64)>)> = m
        .truth
        .iter()
        .flat_map(|o| outline(&o.geometry, view).into_iter().map(|l| (false, l)))
        .chain(
            m.learned
                .iter()
                .flat_map(|o| outline(&o.geometry, view).into_iter().map(|l| (true, l))),
        )
        .collect();
    let points = || path.iter().chain(shapes.iter().flat_map(|(_, l)| l.iter()));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in points() {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = 0.05 * (x1 - x0).max(y1 - y0).max(0.05);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad * 3.0);
    let (title, ylabel) = match view {
        View::Top => (
            format!("{}: learned map against the world, top view", m.name),
            "y (m)",
        ),
        View::Side => ("side view".to_string(), "z (m)"),
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    axis_style(&mut mesh);
    mesh.x_desc("x (m)").y_desc(ylabel).draw().map_err(err)?;
    let faint = RGBColor(190, 190, 230);
    chart
        .draw_series(LineSeries::new(path.iter().copied(), faint.stroke_width(1)))
        .map_err(err)?
        .label("robot path (object centre)")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], faint.stroke_width(2)));
    let grey = RGBColor(110, 110, 110);
    let learned = RGBColor(200, 40, 40);
    let mut labelled = [false, false];
    for (is_learned, line) in &shapes {
        let (color, width) = if *is_learned { (learned, 2) } else { (grey, 4) };
        let series = chart
            .draw_series(LineSeries::new(
                line.iter().copied(),
                color.stroke_width(width),
            ))
            .map_err(err)?;
        let k = *is_learned as usize;
        if !labelled[k] {
            labelled[k] = true;
            let name = if *is_learned {
                "learned (object-centre geometry)"
            } else {
                "world (object-centre geometry)"
            };
            series.label(name).legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], color.stroke_width(3))
            });
        }
    }
    legend(&mut chart)
}

fn figure<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, m: &MapPlot) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let (top, side) = root.split_vertically(560);
    panel(&top, m, View::Top)?;
    panel(&side, m, View::Side)
}

/// Writes `learned-map.svg` and `learned-map.png` into `dir`.
pub fn write_map(dir: &Path, m: &MapPlot) -> Result<Vec<PathBuf>, String> {
    register_font();
    let mut files = Vec::new();
    both!(dir, "learned-map", (1000, 960), m, figure, files);
    Ok(files)
}
