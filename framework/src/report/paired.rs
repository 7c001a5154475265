//! The contact NRMSE paired by command: the force the local model rendered
//! when it sent command k against the force the robot measured when it
//! executed command k.
//!
//! The same-instant NRMSE (eq. 6.2 as the thesis computes it) compares the
//! rendered and measured forces of one tick. Under a one-way delay d the
//! robot executes at t + d what the operator commanded at t, so that figure
//! scores the delay as model error even for a perfect model. Pairing by
//! the command's sequence number ([`crate::plugin::ReportMsg::command`])
//! measures the model alone, and pairs correctly under jitter (a command
//! overtaken by a newer one is never executed, so it is left out) and loss
//! (a lost command is never executed either). With no delay both figures
//! are the same. A zone is the robot's (its ground truth): the commands
//! it executed in the zone, rendered when they were sent, before the zone
//! began on the local site's clock if the link delays them.

use crate::metrics::nrmse;
use crate::record::TickRecord;

/// For each command sequence number, the record of the tick that sent it.
pub(super) struct Sent {
    at: Vec<Option<usize>>,
}

impl Sent {
    /// Indexes `records` by the command each sent.
    pub(super) fn of(records: &[TickRecord]) -> Self {
        let last = records.iter().map(|r| r.command).max().unwrap_or(0);
        let mut at = vec![None; last as usize + 1];
        for (i, r) in records.iter().enumerate() {
            if r.command > 0 {
                at[r.command as usize] = Some(i);
            }
        }
        Sent { at }
    }

    /// The pairs of a zone as the robot lived it, the ticks `zone` of
    /// `records`: for each command first executed there, (the record that
    /// sent it, the record that executed it). A command sent while clutched
    /// does not exist (none is sent), so only engaged rendering is paired.
    fn pairs<'r>(
        &'r self,
        records: &'r [TickRecord],
        zone: std::ops::RangeInclusive<usize>,
    ) -> impl Iterator<Item = (&'r TickRecord, &'r TickRecord)> + 'r {
        zone.filter_map(move |j| {
            let k = records[j].remote.command;
            let first = j == 0 || records[j - 1].remote.command != k;
            let i = self.at.get(k as usize).copied().flatten()?;
            (k > 0 && first).then(|| (&records[i], &records[j]))
        })
    }

    /// NRMSE per axis (x, y, z) over the pairs of `zone`: the force the
    /// robot measured executing each command against the force rendered
    /// when it was sent; None on an axis whose measured force does not
    /// vary, or with no pair.
    pub(super) fn nrmse(
        &self,
        records: &[TickRecord],
        zone: std::ops::RangeInclusive<usize>,
    ) -> [Option<f64>; 3] {
        let pairs: Vec<_> = self
            .pairs(records, zone)
            .map(|(sent, done)| (sent.rendered.force, done.remote.state.wrench.force))
            .collect();
        let axis = |i: usize| {
            let (rendered, measured): (Vec<f64>, Vec<f64>) =
                pairs.iter().map(|(f, m)| (f[i], m[i])).unzip();
            nrmse(&measured, &rendered)
        };
        [axis(0), axis(1), axis(2)]
    }

    /// Of the pairs of `zone`, how many were `right` (judged on the record
    /// that sent the command and the one that executed it), and how many
    /// there were.
    pub(super) fn count(
        &self,
        records: &[TickRecord],
        zone: std::ops::RangeInclusive<usize>,
        right: impl Fn(&TickRecord, &TickRecord) -> bool,
    ) -> (usize, usize) {
        self.pairs(records, zone)
            .fold((0, 0), |(r, n), (sent, done)| {
                (r + usize::from(right(sent, done)), n + 1)
            })
    }
}
