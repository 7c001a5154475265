//! Plots of a run, as PNG and SVG, in the style of the thesis's figures:
//! the switch timeline against the ground truth (Fig. 7.1), the rendered
//! parameters over time against the truth (Fig. 7.2), and the rendered
//! against the measured force per axis with the REE instants marked
//! (Fig. 7.3). The font (DejaVu Sans) is embedded so that PNG text renders
//! on any machine.

use mmt_framework::plugin::SwitchMode;
use mmt_framework::record::TickRecord;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// Plot every `STRIDE`-th tick: 10 ms at 1 kHz is finer than any figure.
const STRIDE: usize = 10;

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// What the plots need of a run.
pub struct PlotData<'a> {
    /// The records.
    pub records: &'a [TickRecord],
    /// The right submodel at each record, from the ground truth.
    pub truth: &'a [Option<u16>],
    /// Submodel ids.
    pub submodels: &'a [String],
    /// The run's name.
    pub name: &'a str,
}

pub(crate) fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Text sizes, px, on the 1400 px wide figures: readable when a figure is
/// shrunk to a column's width.
const LABEL_PX: u32 = 16;
const AXIS_PX: u32 = 18;

/// Draws a chart's series legend in the figures' one style.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), String> {
    legend_at(chart, SeriesLabelPosition::UpperRight)
}

/// [`legend`] at `position`, where a figure knows its data leave room.
pub(crate) fn legend_at<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", LABEL_PX))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)
}

/// The tick labels' and axis descriptions' size, the same on every figure.
pub(crate) fn axis_style<DB: DrawingBackend, X: Ranged, Y: Ranged>(
    mesh: &mut plotters::chart::MeshStyle<'_, '_, X, Y, DB>,
) {
    mesh.label_style(("sans-serif", LABEL_PX))
        .axis_desc_style(("sans-serif", AXIS_PX));
}

/// Markers that tell series apart without colour.
#[derive(Clone, Copy)]
pub(crate) enum Marker {
    Circle,
    Triangle,
    Square,
    Cross,
}

pub(crate) const MARKERS: [Marker; 4] = [
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
    Marker::Cross,
];

impl Marker {
    /// The marker at `at` (backend pixels, relative to its anchor).
    pub(crate) fn element<DB: DrawingBackend>(
        self,
        at: (i32, i32),
        color: RGBColor,
    ) -> DynElement<'static, DB, (i32, i32)> {
        let (x, y) = at;
        match self {
            Marker::Circle => Circle::new((x, y), 5, color.filled()).into_dyn(),
            Marker::Triangle => TriangleMarker::new((x, y), 7, color.filled()).into_dyn(),
            Marker::Square => {
                Rectangle::new([(x - 5, y - 5), (x + 5, y + 5)], color.filled()).into_dyn()
            }
            Marker::Cross => Cross::new((x, y), 6, color.stroke_width(2)).into_dyn(),
        }
    }
}

/// Runs of equal values over the records: (from, to, value), s.
fn runs(points: impl Iterator<Item = (f64, Option<u16>)>) -> Vec<(f64, f64, u16)> {
    let mut out: Vec<(f64, f64, u16)> = Vec::new();
    let mut open: Option<(f64, f64, u16)> = None;
    for (t, v) in points {
        match (open.as_mut(), v) {
            (Some(o), Some(v)) if o.2 == v => o.1 = t,
            (_, v) => {
                out.extend(open.take());
                open = v.map(|v| (t, t, v));
            }
        }
    }
    out.extend(open);
    out
}

/// True when the run's policy reported a belief over the submodels.
fn has_belief(d: &PlotData) -> bool {
    d.records
        .iter()
        .any(|r| !r.belief.probabilities().is_empty())
}

/// The switch timeline, with each submodel's probability under it when
/// the policy keeps one (the multiple-model policy's posterior).
fn timeline<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &PlotData) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    if has_belief(d) {
        let (top, bottom) = root.split_vertically(500);
        selections(&top, d)?;
        return belief(&bottom, d);
    }
    selections(root, d)
}

/// Each submodel's probability over time, a line each.
fn belief<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &PlotData) -> Result<(), String> {
    let end = d.records.last().map_or(1.0, |r| r.t);
    let mut chart = ChartBuilder::on(root)
        .caption(
            "probability of each submodel (the policy's posterior)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..end, 0.0..1.05)
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    axis_style(&mut mesh);
    mesh.x_desc("time (s)")
        .y_desc("probability")
        .draw()
        .map_err(err)?;
    let colours = [
        BLUE,
        RGBColor(230, 120, 0),
        RGBColor(0, 150, 0),
        RGBColor(160, 0, 160),
    ];
    for (i, name) in d
        .submodels
        .iter()
        .enumerate()
        .take(mmt_framework::plugin::MAX_BELIEF)
    {
        let colour = colours[i % colours.len()];
        let points: Vec<(f64, f64)> = d
            .records
            .iter()
            .step_by(STRIDE)
            .filter_map(|r| {
                let p = r.belief.probabilities().get(i)?;
                Some((r.t, f64::from(*p)))
            })
            .collect();
        chart
            // One pixel wide: plotters' bitmap backend draws a wider
            // polyline's vertical steps as spikes across the figure.
            .draw_series(LineSeries::new(points, colour.stroke_width(1)))
            .map_err(err)?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    legend(&mut chart)
}

fn selections<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &PlotData,
) -> Result<(), String> {
    let end = d.records.last().map_or(1.0, |r| r.t);
    let n = d.submodels.len() as f64;
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "{}: selected submodel against the truth (cf. Fig. 7.1)",
                d.name
            ),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..end, -0.5..(n - 0.5))
        .map_err(err)?;
    let names = d.submodels.to_vec();
    let mut mesh = chart.configure_mesh();
    axis_style(&mut mesh);
    mesh.x_desc("time (s)")
        .y_desc("submodel")
        .y_labels(d.submodels.len())
        .y_label_formatter(&move |y| {
            let i = y.round() as usize;
            if (y - y.round()).abs() < 1e-6 {
                names.get(i).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .draw()
        .map_err(err)?;
    let truth = runs(d.records.iter().zip(d.truth).map(|(r, t)| (r.t, *t)));
    // One bar per run of equal values, not a dot per tick: the SVG stays
    // small (it was 15 000 circles) and a bar is what it means.
    let bar = |(from, to, v): (f64, f64, u16), offset: f64, colour: RGBColor| {
        let y = v as f64 + offset;
        Rectangle::new(
            [(from, y - 0.025), (to.max(from + 1e-3), y + 0.025)],
            colour.filled(),
        )
    };
    chart
        .draw_series(truth.into_iter().map(|r| bar(r, 0.08, BLACK)))
        .map_err(err)?
        .label("ground truth")
        .legend(|(x, y)| Rectangle::new([(x, y - 3), (x + 24, y + 3)], BLACK.filled()));
    let selected = runs(
        d.records
            .iter()
            .map(|r| (r.t, r.selection.map(|s| s.submodel))),
    );
    chart
        .draw_series(selected.into_iter().map(|r| bar(r, -0.08, BLUE)))
        .map_err(err)?
        .label("selected")
        .legend(|(x, y)| Rectangle::new([(x, y - 3), (x + 24, y + 3)], BLUE.filled()));
    for (mode, color) in [
        (SwitchMode::Detection, RGBColor(230, 120, 0)),
        (SwitchMode::Update, RGBColor(0, 150, 0)),
        (SwitchMode::Recall, RGBColor(160, 0, 160)),
        (SwitchMode::Estimation, RGBColor(200, 0, 0)),
    ] {
        let points: Vec<(f64, f64)> = d
            .records
            .iter()
            .filter(|r| r.switched)
            .filter_map(|r| {
                r.selection
                    .filter(|s| s.mode == mode)
                    .map(|s| (r.t, s.submodel as f64 - 0.08))
            })
            .collect();
        if points.is_empty() {
            continue;
        }
        chart
            .draw_series(
                points
                    .iter()
                    .map(|p| TriangleMarker::new(*p, 7, color.filled())),
            )
            .map_err(err)?
            .label(format!("{mode:?}"))
            .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, color.filled()));
    }
    legend(&mut chart)?;
    Ok(())
}

fn parameters<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &PlotData,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let end = d.records.last().map_or(1.0, |r| r.t);
    let panels = root.split_evenly((2, 1));
    for (k, (panel, label)) in panels
        .iter()
        .zip(["mass m (kg)", "friction mu"])
        .enumerate()
    {
        let rendered: Vec<(f64, f64)> = d
            .records
            .iter()
            .step_by(STRIDE)
            .filter_map(|r| r.selection.map(|s| (r.t, s.theta[k])))
            .collect();
        let truth: Vec<(f64, f64)> = d
            .records
            .iter()
            .step_by(STRIDE)
            .filter_map(|r| {
                r.remote
                    .truth
                    .map(|g| (r.t, if k == 0 { g.mass } else { g.kinetic_friction }))
            })
            .collect();
        let hi = rendered
            .iter()
            .chain(&truth)
            .map(|p| p.1)
            .fold(0.1f64, f64::max)
            // Headroom above the data for the legend, which sits there.
            * 1.5;
        let lo = rendered
            .iter()
            .chain(&truth)
            .map(|p| p.1)
            .fold(0.0f64, f64::min);
        let mut chart = ChartBuilder::on(panel)
            .caption(
                if k == 0 {
                    format!(
                        "{}: rendered parameters against the truth (cf. Fig. 7.2)",
                        d.name
                    )
                } else {
                    String::new()
                },
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..end, lo..hi)
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        axis_style(&mut mesh);
        mesh.x_desc("time (s)").y_desc(label).draw().map_err(err)?;
        chart
            .draw_series(LineSeries::new(truth, BLACK.stroke_width(2)))
            .map_err(err)?
            .label("truth")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        chart
            .draw_series(LineSeries::new(rendered, BLUE.stroke_width(2)))
            .map_err(err)?
            .label("rendered")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
        legend(&mut chart)?;
    }
    Ok(())
}

fn forces<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &PlotData) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let end = d.records.last().map_or(1.0, |r| r.t);
    let updates: Vec<f64> = d
        .records
        .iter()
        .filter(|r| {
            r.switched
                && r.selection
                    .is_some_and(|s| matches!(s.mode, SwitchMode::Update | SwitchMode::Estimation))
        })
        .map(|r| r.t)
        .collect();
    for (axis, panel) in root.split_evenly((3, 1)).iter().enumerate() {
        let measured: Vec<(f64, f64)> = d
            .records
            .iter()
            .step_by(STRIDE)
            .map(|r| (r.t, r.remote.state.wrench.force[axis]))
            .collect();
        let rendered: Vec<(f64, f64)> = d
            .records
            .iter()
            .step_by(STRIDE)
            .map(|r| (r.t, r.rendered.force[axis]))
            .collect();
        let hi = measured
            .iter()
            .chain(&rendered)
            .map(|p| p.1)
            .fold(1.0f64, f64::max)
            .min(30.0);
        let lo = measured
            .iter()
            .chain(&rendered)
            .map(|p| p.1)
            .fold(-1.0f64, f64::min)
            .max(-30.0);
        // Headroom above the data for the legend, which sits there.
        let hi = hi + 0.35 * (hi - lo);
        let mut chart = ChartBuilder::on(panel)
            .caption(
                if axis == 0 {
                    format!("{}: rendered against measured force (cf. Fig. 7.3)", d.name)
                } else {
                    String::new()
                },
                ("sans-serif", 20),
            )
            .margin(8)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..end, lo..hi)
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        axis_style(&mut mesh);
        mesh.x_desc("time (s)")
            .y_desc(format!("F{} (N)", ["x", "y", "z"][axis]))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(
                updates.iter().map(|t| {
                    PathElement::new(vec![(*t, lo), (*t, hi)], RGBColor(0, 150, 0).mix(0.6))
                }),
            )
            .map_err(err)?
            .label("REE < 1 % (parameters sent)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(0, 150, 0)));
        chart
            .draw_series(LineSeries::new(measured, BLACK))
            .map_err(err)?
            .label("measured (F/T)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        chart
            .draw_series(LineSeries::new(rendered, RED))
            .map_err(err)?
            .label("rendered")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
        if axis == 0 {
            // A run starts in free space, near zero force, so the upper
            // left has room.
            legend_at(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
    }
    Ok(())
}

/// Draws one figure with `$draw` into `<stem>.svg` and `<stem>.png`.
macro_rules! both {
    ($dir:expr, $stem:literal, $size:expr, $data:expr, $draw:ident, $files:expr) => {{
        let svg_path = $dir.join(concat!($stem, ".svg"));
        let png_path = $dir.join(concat!($stem, ".png"));
        {
            let root = SVGBackend::new(&svg_path, $size).into_drawing_area();
            $draw(&root, $data)?;
            root.present().map_err(err)?;
        }
        {
            let root = BitMapBackend::new(&png_path, $size).into_drawing_area();
            $draw(&root, $data)?;
            root.present().map_err(err)?;
        }
        $files.push(svg_path);
        $files.push(png_path);
    }};
}

mod first_contact;
mod map;
mod sweep;
pub use first_contact::{write_first_contact, FirstContact};
pub use map::{write_map, MapPlot};
pub use sweep::write_sweep;

/// Writes `timeline`, `parameters` and `forces` as SVG and PNG into `dir`.
pub fn write_plots(dir: &Path, d: &PlotData) -> Result<Vec<PathBuf>, String> {
    register_font();
    let mut files = Vec::new();
    let height = if has_belief(d) { 850 } else { 500 };
    both!(dir, "timeline", (1400, height), d, timeline, files);
    both!(dir, "parameters", (1400, 700), d, parameters, files);
    both!(dir, "forces", (1400, 900), d, forces, files);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::runs;

    #[test]
    fn equal_values_make_one_run_and_a_gap_ends_it() {
        let points = [
            (0.0, Some(0)),
            (0.1, Some(0)),
            (0.2, Some(1)),
            (0.3, None),
            (0.4, Some(1)),
            (0.5, Some(1)),
        ];
        assert_eq!(
            runs(points.into_iter()),
            [(0.0, 0.1, 0), (0.2, 0.2, 1), (0.4, 0.5, 1)]
        );
        assert!(runs(std::iter::empty()).is_empty());
    }
}
