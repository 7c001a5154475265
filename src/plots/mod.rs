//! Plots of a run, as PNG and SVG, in the style of the thesis's figures:
//! the switch timeline against the ground truth (Fig. 7.1), the rendered
//! parameters over time against the truth (Fig. 7.2), and the rendered
//! against the measured force per axis with the REE instants marked
//! (Fig. 7.3). The font (DejaVu Sans) is embedded so that PNG text renders
//! on any machine.

use mmt_framework::plugin::SwitchMode;
use mmt_framework::runtime::TickRecord;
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

/// Draws a chart's series legend in the figures' one style.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)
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
        .x_label_area_size(40)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..end, 0.0..1.05)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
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
        .x_label_area_size(40)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..end, -0.5..(n - 0.5))
        .map_err(err)?;
    let names = d.submodels.to_vec();
    chart
        .configure_mesh()
        .x_desc("time (s)")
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
    let truth: Vec<(f64, f64)> = d
        .records
        .iter()
        .zip(d.truth)
        .step_by(STRIDE)
        .filter_map(|(r, t)| t.map(|t| (r.t, t as f64 + 0.08)))
        .collect();
    chart
        .draw_series(truth.iter().map(|p| Circle::new(*p, 1, BLACK.filled())))
        .map_err(err)?
        .label("ground truth")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, BLACK.filled()));
    let selected: Vec<(f64, f64)> = d
        .records
        .iter()
        .step_by(STRIDE)
        .filter_map(|r| r.selection.map(|s| (r.t, s.submodel as f64 - 0.08)))
        .collect();
    chart
        .draw_series(selected.iter().map(|p| Circle::new(*p, 1, BLUE.filled())))
        .map_err(err)?
        .label("selected")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, BLUE.filled()));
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
                r.truth
                    .map(|g| (r.t, if k == 0 { g.mass } else { g.kinetic_friction }))
            })
            .collect();
        let hi = rendered
            .iter()
            .chain(&truth)
            .map(|p| p.1)
            .fold(0.1f64, f64::max)
            * 1.2;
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
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..end, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(label)
            .draw()
            .map_err(err)?;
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
            .map(|r| (r.t, r.measured.force[axis]))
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
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..end, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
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
            legend(&mut chart)?;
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

mod sweep;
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
