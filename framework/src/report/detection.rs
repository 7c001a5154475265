//! Remote detection scored against the force: when the measured
//! force first left the free-space prediction in a contact zone, when the
//! remote site confirmed the zone, and the remote detections that named a
//! submodel the truth did not have.
//!
//! The free-space prediction is the remote site's own: the a-priori error
//! of the free submodel's estimator, which runs until the remote site
//! detects a contact. So the departure needs no ground truth and holds on
//! hardware; only the zones and the false detections need the simulator.

use crate::plugin::{SubmodelId, TrueZone};
use crate::record::TickRecord;
use serde::Serialize;

/// How far the measured force must leave the free-space prediction on some
/// axis to count as a departure, N: the sensor's noise bound. Well above the
/// simulated Mini40's noise (σ ≤ 0.04 N, resolution ≤ 0.08 N) and the free
/// model's own error in motion (≤ 0.3 N on the thesis protocol), well below
/// a contact's (the weight, 3.4 N, leaving the sensor on a table).
pub const DEPARTURE_BOUND: f64 = 0.5;

/// Consecutive ticks the residual must stay beyond [`DEPARTURE_BOUND`]
/// for a departure (unless the free model stops first): a contact holds
/// it, a mispredicted acceleration (a free stroke's start or stop) passes
/// it for a tick or two.
const PERSIST: usize = 5;

/// How long before a zone's ground-truth entry its detection is looked
/// for, s: the truth and the sensor see the first touch within a tick or
/// two. Its departure is looked for from the entry on: a touch before it
/// (grazing a block's top on the way to its pocket) belongs to the zone
/// before.
const LEAD: f64 = 0.2;

/// How long after the truth left a zone a detection of it still counts as
/// late rather than false, s.
const LAG: f64 = 0.2;

/// A remote detection of a submodel the truth did not have at the time nor
/// in the `LAG` before it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FalseDetection {
    /// When, s.
    pub t: f64,
    /// The submodel detected.
    pub submodel: String,
    /// The ground-truth zone at the time.
    pub truth: String,
}

/// The first tick in `[start, end]` from which the free submodel's
/// a-priori error stayed beyond [`DEPARTURE_BOUND`] on some axis for
/// [`PERSIST`] ticks, or until the free estimator stopped (the remote site
/// detected the contact and runs the contact's estimator instead); `None`
/// when the free estimator did not run then (a run that starts in contact).
pub(super) fn force_departure(
    records: &[TickRecord],
    free: SubmodelId,
    start: f64,
    end: f64,
) -> Option<f64> {
    let mut from: Option<(f64, usize)> = None;
    for r in records.iter().filter(|r| r.t >= start && r.t <= end) {
        let mut errors = r
            .remote
            .estimates
            .iter()
            .flatten()
            .filter(|e| e.submodel == free && e.channel < 3)
            .peekable();
        if errors.peek().is_none() {
            // The free model stopped: a departure that held until now holds.
            if let Some((t, _)) = from {
                return Some(t);
            }
            continue;
        }
        if errors.any(|e| e.error.abs() > DEPARTURE_BOUND) {
            let (t, n) = from.unwrap_or((r.t, 0));
            if n + 1 == PERSIST {
                return Some(t);
            }
            from = Some((t, n + 1));
        } else {
            from = None;
        }
    }
    None
}

/// The first remote detection of `submodel` in `[start − LEAD, end]`.
pub(super) fn remote_detection(
    records: &[TickRecord],
    submodel: SubmodelId,
    start: f64,
    end: f64,
) -> Option<f64> {
    records
        .iter()
        .filter(|r| r.t >= start - LEAD && r.t <= end)
        .find(|r| r.remote.detection.is_some_and(|d| d.submodel == submodel))
        .map(|r| r.t)
}

/// Every remote detection whose submodel the truth had neither at its tick
/// nor within the [`LAG`] before it; ticks without a truth, or whose zone
/// has no right submodel (a transition), do not make a detection false.
pub(super) fn false_detections(
    records: &[TickRecord],
    truth_submodel: &impl Fn(TrueZone, Option<u16>) -> Option<SubmodelId>,
    name: &impl Fn(SubmodelId) -> String,
    zone_name: fn(TrueZone) -> &'static str,
) -> Vec<FalseDetection> {
    let mut out = Vec::new();
    for (i, r) in records.iter().enumerate() {
        let Some(d) = r.remote.detection else {
            continue;
        };
        let from = records[..=i].partition_point(|q| q.t < r.t - LAG);
        let right = records[from..=i].iter().any(|q| match q.remote.truth {
            None => true,
            Some(t) => truth_submodel(t.zone, t.object).is_none_or(|s| s == d.submodel),
        });
        if !right {
            out.push(FalseDetection {
                t: r.t,
                submodel: name(d.submodel),
                truth: r.remote.truth.map_or("-", |t| zone_name(t.zone)).into(),
            });
        }
    }
    out
}
