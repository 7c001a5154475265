//! Tick records a real-time run could not log (design §9: the tick never
//! waits for the log writer; a full queue drops the record). Counted where
//! they are dropped, on the tick's thread without allocating, so that the
//! report says what is missing: when, in which ground-truth zones, and how
//! many switches and detections went with them. The scores are computed
//! over the records that were kept, and the zones a gap touches are named.

use super::RunReport;
use crate::plugin::TrueZone;
use crate::record::TickRecord;
use serde::Serialize;

/// At most this many gaps are itemised; later ones are only counted.
pub const MAX_GAPS: usize = 64;

/// A run of consecutive records the writer did not take.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Gap {
    /// Time of the first dropped record, s.
    pub from: f64,
    /// Time of the last dropped record, s.
    pub to: f64,
    /// Records dropped.
    pub ticks: u64,
    /// The ground-truth zones the dropped records were in.
    pub zones: Vec<String>,
    /// Dropped records that carried a switch.
    pub switches: u64,
    /// Dropped records that carried a detection (either site's).
    pub detections: u64,
}

/// What a run dropped, as the report states it.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Dropped {
    /// Records dropped in all.
    pub ticks: u64,
    /// The gaps, in order (the first [`MAX_GAPS`]).
    pub gaps: Vec<Gap>,
}

/// Counts dropped records on the tick's thread; allocates only when made.
pub struct DropMeter {
    ticks: u64,
    gaps: Vec<(f64, f64, u64, [bool; 4], u64, u64)>,
    /// Whether the record before this one was dropped too.
    in_gap: bool,
    /// Whether the open gap is itemised (the first [`MAX_GAPS`] are).
    itemised: bool,
}

impl Default for DropMeter {
    fn default() -> Self {
        DropMeter {
            ticks: 0,
            gaps: Vec::with_capacity(MAX_GAPS),
            in_gap: false,
            itemised: false,
        }
    }
}

fn zone_index(z: TrueZone) -> usize {
    match z {
        TrueZone::Free => 0,
        TrueZone::Surface => 1,
        TrueZone::Cavity => 2,
        TrueZone::Transition => 3,
    }
}

const ZONE_NAMES: [&str; 4] = ["Free", "Surface", "Cavity", "Transition"];

impl DropMeter {
    /// `r` was kept: a gap, if one was open, ends.
    pub fn kept(&mut self) {
        self.in_gap = false;
    }

    /// `r` could not be logged.
    pub fn dropped(&mut self, r: &TickRecord) {
        self.ticks += 1;
        if !self.in_gap {
            self.in_gap = true;
            // Within the capacity reserved when the meter was made.
            self.itemised = self.gaps.len() < MAX_GAPS;
            if self.itemised {
                self.gaps.push((r.t, r.t, 0, [false; 4], 0, 0));
            }
        }
        if !self.itemised {
            return;
        }
        if let Some(g) = self.gaps.last_mut() {
            g.1 = r.t;
            g.2 += 1;
            if let Some(truth) = r.remote.truth {
                g.3[zone_index(truth.zone)] = true;
            }
            g.4 += u64::from(r.switched);
            g.5 += u64::from(r.local_detection.is_some() || r.remote.detection.is_some());
        }
    }

    /// Records dropped so far.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// The summary, or None when nothing was dropped.
    pub fn finish(self) -> Option<Dropped> {
        (self.ticks > 0).then(|| Dropped {
            ticks: self.ticks,
            gaps: self
                .gaps
                .into_iter()
                .map(|(from, to, ticks, zones, switches, detections)| Gap {
                    from,
                    to,
                    ticks,
                    zones: (0..4)
                        .filter(|&i| zones[i])
                        .map(|i| ZONE_NAMES[i].to_string())
                        .collect(),
                    switches,
                    detections,
                })
                .collect(),
        })
    }
}

impl RunReport {
    /// Records what the run dropped, marking each zone a gap touches.
    pub fn set_dropped(&mut self, dropped: Option<Dropped>) {
        if let Some(d) = &dropped {
            let spans: Vec<(f64, f64)> = self.zones.iter().map(|z| (z.start, z.end)).collect();
            for (i, z) in self.zones.iter_mut().enumerate() {
                let next_start = spans.get(i + 1).map_or(f64::INFINITY, |s| s.0);
                let previous_end = if i == 0 {
                    f64::NEG_INFINITY
                } else {
                    spans[i - 1].1
                };
                z.dropped_ticks = d
                    .gaps
                    .iter()
                    .filter(|g| {
                        let inside = g.from <= z.end && g.to >= z.start;
                        // A gap between two zones' kept records holds the
                        // end of one and the start of the other.
                        let named = g.zones.contains(&z.zone);
                        let just_after = z.end <= g.from && g.to <= next_start;
                        let just_before = previous_end <= g.from && g.to <= z.start;
                        inside || named && (just_after || just_before)
                    })
                    .map(|g| g.ticks)
                    .sum();
            }
        }
        self.dropped = dropped;
    }
}
