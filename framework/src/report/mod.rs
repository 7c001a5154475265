//! The run report (design §8): the thesis's tables computed from a run's
//! tick records, scored against the ground truth a simulated rig provides.
//!
//! - the switch timeline per ground-truth zone (the analogue of Fig. 7.1);
//! - C_t per zone (Table 7.1, eq. 6.1), from the zone's entry and from the
//!   system's own detection where it has one;
//! - NRMSE per axis in each zone (Table 7.3, eq. 6.2), rendered against
//!   measured force while the clutch is released;
//! - the fraction of time the selected submodel is the true one, and the
//!   rendered parameters, by the names their submodel declares, against the
//!   truth where the rig knows it, with the time they took to get there.
//!
//! A parameter is scored against the simulator's truth by its name: `m`
//! (the grasped object's mass, kg) and `mu` (the contact's kinetic friction
//! coefficient) are the rig's truths; a plugin whose parameters are named
//! otherwise is reported, not scored.

mod detection;
mod dropped;
mod map;
mod markdown;
mod paired;
mod parameters;
mod provenance;

pub use detection::{FalseDetection, DEPARTURE_BOUND};
pub use dropped::{DropMeter, Dropped, Gap, MAX_GAPS};
pub use map::map_report;
pub use parameters::ParameterScore;
use parameters::{parameter_convergence, truth_of};
pub use provenance::{plugins_used, PluginUse, Provenance, RecordingUse};

use crate::geometry::Geometry;
use crate::metrics::nrmse;
use crate::plugin::{SubmodelId, SwitchMode, TrueZone};
use crate::record::{LinkSummary, Names, TickRecord};
use serde::Serialize;

/// Zones shorter than this are passing contacts, not zones, s.
const MIN_ZONE_S: f64 = 0.05;

/// How far the robot's object may be from the geometry a selection is
/// placed on for the selection to render its constraint where the object
/// touches, m: a table rendered 5 mm above or below the one the object
/// rests on is felt as another table.
pub const RENDERED_SLACK: f64 = 0.005;

/// True when `selection` renders its constraint where the robot's object
/// is at `record`: a selection placed on a plane or a cavity holds the
/// object's centre within [`RENDERED_SLACK`] ([`Geometry::holds`]); one
/// placed in free space (free space itself, or a system without a map,
/// whose submodels anchor where they were engaged) is judged by its
/// submodel alone.
fn renders_where_touched(selection: &crate::plugin::Selection, record: &TickRecord) -> bool {
    match selection.placement.geometry {
        Geometry::Free => true,
        g => g.holds(&record.remote.state.position, RENDERED_SLACK),
    }
}

/// A switch of the local model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Switch {
    /// Time, s.
    pub t: f64,
    /// Why it happened.
    pub mode: String,
    /// Selected submodel id.
    pub submodel: String,
    /// Parameters sent.
    pub theta: Vec<f64>,
}

/// One ground-truth zone of the run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Zone {
    /// Free, Surface or Cavity.
    pub zone: String,
    /// The map object the zone is on (its id in the world), if any.
    pub object: Option<String>,
    /// The submodel that is right here.
    pub submodel: String,
    /// Entry and exit, s.
    pub start: f64,
    /// Exit, s.
    pub end: f64,
    /// Whether this zone was met before in the run.
    pub revisit: bool,
    /// Records of a real-time run the log writer could not take within
    /// the zone (its scores are over the rest).
    #[serde(skip_serializing_if = "is_zero")]
    pub dropped_ticks: u64,
    /// Switches made while in the zone (from 1 s before entry, when the
    /// virtual position leads the object, to its exit).
    pub switches: Vec<Switch>,
    /// C_t from the zone's entry: the first time the right submodel is
    /// rendered with estimated (or recalled) parameters, s.
    pub convergence_from_entry: Option<f64>,
    /// C_t from the system's own detection of the zone, where it has one, s.
    pub convergence_from_detection: Option<f64>,
    /// Fraction of the zone's ticks with the right submodel selected and
    /// rendering its constraint where the object is (within
    /// [`RENDERED_SLACK`] of the geometry it is placed on).
    pub correct_fraction: f64,
    /// The same paired by command (the `paired` module): for each command
    /// the robot executed in the zone, the selection when it was sent,
    /// judged where the robot executed it; None with no command executed.
    /// Under delay the same-instant fraction scores the delay too.
    pub correct_fraction_paired: Option<f64>,
    /// NRMSE of rendered against measured force per axis (x, y, z), both
    /// of the same tick, fractions (eq. 6.2).
    pub nrmse: [Option<f64>; 3],
    /// The same NRMSE paired by command (the `paired` module): for each
    /// command the robot executed in the zone, the force it measured
    /// against the force rendered when the command was sent. Under delay
    /// the model's error without the delay's; with no delay equal to
    /// `nrmse`.
    pub nrmse_paired: [Option<f64>; 3],
    /// The NRMSE a perfect model would score per axis given the sensor's
    /// noise over the zone's measured range ([`crate::metrics::noise_floor`]).
    pub noise_floor: [Option<f64>; 3],
    /// Largest one-tick change of the device force in the zone, N.
    pub max_device_step: f64,
    /// RMS of the device force's rate in the zone, N/s.
    pub device_rate_rms: f64,
    /// RMS of the measured (F/T) force's rate in the zone, N/s.
    pub measured_rate_rms: f64,
    /// The zone's submodel's parameters last rendered in the zone.
    pub parameters: Vec<ParameterScore>,
    /// Parameter C_t: from the zone's entry until every parameter with a
    /// truth, whenever the zone's submodel is rendered, is within 5 % (the
    /// mass) or 0.02 (μ) of it and stays there, s; 0 when it already was at
    /// entry; None when it never settles (or nothing has a truth).
    pub parameter_convergence: Option<f64>,
    /// When the measured force first left the remote site's free-space
    /// prediction by more than [`DEPARTURE_BOUND`], from the zone's entry,
    /// s; contact zones only, and only while the free estimator ran.
    pub force_departure: Option<f64>,
    /// The remote site's first detection of the zone's submodel, from 0.2 s
    /// before entry, s.
    pub remote_detection: Option<f64>,
    /// `remote_detection − force_departure`, s.
    pub detection_latency: Option<f64>,
    /// The rendered parameter named `m` minus the true mass, kg.
    pub mass_error: Option<f64>,
    /// The rendered parameter named `mu` minus the true kinetic μ.
    pub friction_error: Option<f64>,
}

/// The report of one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunReport {
    /// The environment's name.
    pub environment: String,
    /// Simulated duration, s.
    pub duration: f64,
    /// Ticks run.
    pub ticks: usize,
    /// Every zone, in order.
    pub zones: Vec<Zone>,
    /// Fraction of the run's zone ticks with the right submodel selected
    /// and rendering its constraint where the object is.
    pub correct_fraction: f64,
    /// The same paired by command, over the run's zones.
    pub correct_fraction_paired: Option<f64>,
    /// Largest device force sent, N.
    pub max_device_force: f64,
    /// Remote detections of a submodel the truth did not have.
    pub false_detections: Vec<FalseDetection>,
    /// Deadline figures per thread, when the run was paced in real time.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub deadlines: Vec<crate::runtime::Deadlines>,
    /// What the link counted and measured, for runs over a network link or
    /// split across processes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkSummary>,
    /// How the run ended, when it ended in its safe state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop: Option<StopSummary>,
    /// The records a real-time run could not log, when it dropped any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dropped: Option<Dropped>,
    /// What produced the run, when the command that ran it knows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// The map learned from touch, scored against the world, when the map
    /// was learned ([`crate::mapping`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<crate::mapping::MapReport>,
}

impl RunReport {
    /// True when some zone's NRMSE paired by command differs from its
    /// same-instant one: the link delayed the commands (with no delay the
    /// paired figures repeat the others and the report leaves them out).
    pub fn paired_differs(&self) -> bool {
        self.zones.iter().any(|z| z.nrmse_paired != z.nrmse)
    }
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// A safe stop as the report states it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StopSummary {
    /// The tick it happened on, counted from 1.
    pub tick: u64,
    /// Its time, s.
    pub t: f64,
    /// The plugin that failed, panicked or was interrupted.
    pub plugin: String,
    /// What happened and what the safe state was, as the terminal says it.
    pub message: String,
    /// The driver's own words (e.g. the robot's error text).
    pub detail: Option<String>,
}

impl StopSummary {
    /// The summary of `stop`.
    pub fn of(stop: &crate::runtime::SafeStop) -> StopSummary {
        StopSummary {
            tick: stop.tick,
            t: stop.t,
            plugin: stop.plugin.clone(),
            message: stop.to_string(),
            detail: stop.detail.clone(),
        }
    }
}

fn zone_name(z: TrueZone) -> &'static str {
    match z {
        TrueZone::Free => "Free",
        TrueZone::Surface => "Surface",
        TrueZone::Cavity => "Cavity",
        TrueZone::Transition => "Transition",
    }
}

fn mode_name(m: SwitchMode) -> &'static str {
    match m {
        SwitchMode::Detection => "detection",
        SwitchMode::Update => "update",
        SwitchMode::Recall => "recall",
        SwitchMode::Estimation => "estimation",
    }
}

/// Builds the report of a run of an environment whose submodels are `ids`,
/// where `truth_submodel` names the right submodel of a zone and object.
pub fn report(
    environment: &str,
    names: &Names,
    truth_submodel: impl Fn(TrueZone, Option<u16>) -> Option<SubmodelId>,
    records: &[TickRecord],
) -> RunReport {
    let mut segments: Vec<(TrueZone, Option<u16>, usize, usize)> = Vec::new();
    for (i, r) in records.iter().enumerate() {
        let Some(truth) = r.remote.truth else {
            continue;
        };
        match segments.last_mut() {
            Some((z, o, _, end)) if *z == truth.zone && *o == truth.object => *end = i,
            _ => segments.push((truth.zone, truth.object, i, i)),
        }
    }
    let name = |s: SubmodelId| names.submodel(s);
    let dt = if records.len() > 1 {
        records[1].t - records[0].t
    } else {
        1e-3
    };
    let free = truth_submodel(TrueZone::Free, None);
    let sent = paired::Sent::of(records);
    let mut seen: Vec<(TrueZone, Option<u16>)> = Vec::new();
    let (mut right, mut counted) = (0usize, 0usize);
    let (mut right_paired, mut counted_paired) = (0usize, 0usize);
    let mut zones = Vec::new();
    for &(zone, object, a, b) in &segments {
        if zone == TrueZone::Transition || (b - a) as f64 * dt < MIN_ZONE_S {
            continue;
        }
        let Some(expected) = truth_submodel(zone, object) else {
            continue;
        };
        let revisit = seen.contains(&(zone, object));
        seen.push((zone, object));
        let (start, end) = (records[a].t, records[b].t);
        let ticks = &records[a..=b];
        let lead = records.iter().filter(|r| r.t >= start - 1.0 && r.t <= end);
        let switches: Vec<Switch> = lead
            .filter(|r| r.switched)
            .filter_map(|r| {
                let s = r.selection?;
                Some(Switch {
                    t: r.t,
                    mode: mode_name(s.mode).into(),
                    submodel: name(s.submodel),
                    theta: s.theta[..2].to_vec(),
                })
            })
            .collect();
        let converged = |r: &&TickRecord| {
            r.switched
                && r.selection.is_some_and(|s| {
                    s.submodel == expected
                        && matches!(
                            s.mode,
                            SwitchMode::Update | SwitchMode::Recall | SwitchMode::Estimation
                        )
                })
        };
        let converged_at = records
            .iter()
            .filter(|r| r.t >= start - 1.0 && r.t <= end)
            .find(converged)
            .map(|r| r.t);
        let detected_at = records
            .iter()
            .filter(|r| r.t >= start - 1.0 && r.t <= end)
            .find(|r| {
                r.switched
                    && r.selection
                        .is_some_and(|s| s.submodel == expected && s.mode == SwitchMode::Detection)
            })
            .map(|r| r.t);
        // Converged on entry only if the zone began with a recall of the
        // right submodel (a recall of another one is a wrong switch).
        let recalled = records
            .iter()
            .filter(|r| r.t >= start - 1.0 && r.t <= end && r.switched)
            .find_map(|r| r.selection)
            .is_some_and(|s| s.mode == SwitchMode::Recall && s.submodel == expected);
        let convergence_from_entry = if recalled {
            Some(0.0)
        } else {
            converged_at.map(|t| (t - start).max(0.0))
        };
        let convergence_from_detection = match (recalled, detected_at, converged_at) {
            (true, _, _) => Some(0.0),
            (_, Some(d), Some(c)) => Some(crate::metrics::convergence_time(c, d)),
            _ => None,
        };
        // Right: the zone's submodel selected and rendering its constraint
        // where the object touches (a table selected but placed elsewhere
        // renders nothing the robot feels).
        // Paired by command, the selection when the command was sent is
        // judged where the robot was executing it.
        let right_at = |sent: &TickRecord, done: &TickRecord| {
            sent.selection
                .is_some_and(|s| s.submodel == expected && renders_where_touched(&s, done))
        };
        let good = ticks.iter().filter(|r| right_at(r, r)).count();
        let (good_paired, paired_ticks) = sent.count(records, a..=b, right_at);
        right_paired += good_paired;
        counted_paired += paired_ticks;
        right += good;
        counted += ticks.len();
        let engaged: Vec<&TickRecord> = ticks.iter().filter(|r| !r.clutch).collect();
        let axis = |i: usize| {
            let m: Vec<f64> = engaged
                .iter()
                .map(|r| r.remote.state.wrench.force[i])
                .collect();
            let f: Vec<f64> = engaged.iter().map(|r| r.rendered.force[i]).collect();
            nrmse(&m, &f)
        };
        let floor = |i: usize| {
            let m: Vec<f64> = engaged
                .iter()
                .map(|r| r.remote.state.wrench.force[i])
                .collect();
            crate::metrics::noise_floor(&m)
        };
        let device: Vec<_> = ticks.iter().map(|r| r.device.force).collect();
        let measured: Vec<_> = ticks.iter().map(|r| r.remote.state.wrench.force).collect();
        // From the tick before the zone, so that a step at entry counts.
        let device_from = &records[a.saturating_sub(1)..=b];
        let device_steps: Vec<_> = device_from.iter().map(|r| r.device.force).collect();
        let (max_device_step, _) = crate::metrics::rate(&device_steps, dt).unwrap_or((0.0, 0.0));
        let (_, device_rate_rms) = crate::metrics::rate(&device, dt).unwrap_or((0.0, 0.0));
        let (_, measured_rate_rms) = crate::metrics::rate(&measured, dt).unwrap_or((0.0, 0.0));
        let truth = records[b].remote.truth.expect("zone ticks have truth");
        // The parameters last rendered for this zone's submodel while in it.
        let rendered = ticks
            .iter()
            .rev()
            .find_map(|r| r.selection.filter(|s| s.submodel == expected));
        let specs = names.parameters(expected);
        let parameters: Vec<ParameterScore> = rendered
            .map(|sel| {
                specs
                    .iter()
                    .enumerate()
                    .take(sel.theta.len())
                    .map(|(i, p)| {
                        let t = truth_of(p.name, zone, &truth).map(|(t, _)| t);
                        ParameterScore {
                            name: p.name.into(),
                            unit: p.unit.into(),
                            value: sel.theta[i],
                            truth: t,
                            error: t.map(|t| sel.theta[i] - t),
                        }
                    })
                    .collect()
            })
            .unwrap_or_default();
        let error_of = |n: &str| {
            parameters
                .iter()
                .find(|p| p.name == n)
                .and_then(|p| p.error)
        };
        let parameter_convergence =
            parameter_convergence(ticks, expected, specs, zone, start, &truth);
        let (force_departure, remote_detection) = match (zone, free) {
            (TrueZone::Surface | TrueZone::Cavity, Some(free)) => (
                detection::force_departure(records, free, start, end),
                detection::remote_detection(records, expected, start, end),
            ),
            _ => (None, None),
        };
        zones.push(Zone {
            zone: zone_name(zone).into(),
            object: object.and_then(|o| names.objects.get(o as usize).cloned()),
            submodel: name(expected),
            start,
            end,
            revisit,
            dropped_ticks: 0,
            switches,
            convergence_from_entry,
            convergence_from_detection,
            correct_fraction: good as f64 / ticks.len() as f64,
            correct_fraction_paired: (paired_ticks > 0)
                .then(|| good_paired as f64 / paired_ticks as f64),
            nrmse: [axis(0), axis(1), axis(2)],
            nrmse_paired: sent.nrmse(records, a..=b),
            noise_floor: [floor(0), floor(1), floor(2)],
            max_device_step,
            device_rate_rms,
            measured_rate_rms,
            force_departure,
            remote_detection,
            detection_latency: force_departure.zip(remote_detection).map(|(f, d)| d - f),
            mass_error: error_of("m"),
            friction_error: error_of("mu"),
            parameters,
            parameter_convergence,
        });
    }
    RunReport {
        environment: environment.into(),
        duration: records.last().map_or(0.0, |r| r.t + dt),
        ticks: records.len(),
        zones,
        correct_fraction: if counted > 0 {
            right as f64 / counted as f64
        } else {
            0.0
        },
        correct_fraction_paired: (counted_paired > 0)
            .then(|| right_paired as f64 / counted_paired as f64),
        max_device_force: records
            .iter()
            .map(|r| r.device.force.norm())
            .fold(0.0, f64::max),
        false_detections: detection::false_detections(records, &truth_submodel, &name, zone_name),
        deadlines: Vec::new(),
        link: None,
        stop: None,
        dropped: None,
        provenance: None,
        map: None,
    }
}

pub use markdown::{deadlines as deadlines_markdown, link as link_markdown, to_markdown};

#[cfg(test)]
mod tests;
