//! The serialisable summary of a run, made for snapshots.

use mmt_framework::config::Environment;
use mmt_framework::record::Names;
use mmt_framework::record::SubmodelNames;
use mmt_framework::record::TickRecord;
use mmt_framework::registry::Registry;
use mmt_framework::report::report;
use mmt_framework::runtime::report_names;
use serde::{Deserialize, Serialize};

/// A run in numbers a reviewer can read: what switched when, how fast the
/// right submodel converged (C_t, eq. 6.1), how well it modelled the forces
/// (NRMSE, eq. 6.2) and how far its parameters were from the truth.
///
/// Times are rounded to the millisecond, percentages to 0.1 %, masses to
/// the gram and friction coefficients to 0.001. `wall_seconds` and plugin
/// sources are machine-specific and redacted by [`crate::settings`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The environment file's stem.
    pub environment: String,
    /// `run.seed`.
    pub seed: u64,
    /// Ticks run.
    pub ticks: usize,
    /// Simulated time, s.
    pub simulated_seconds: f64,
    /// Wall-clock time of the run, s (redacted in snapshots).
    pub wall_seconds: f64,
    /// Every plugin the run used.
    pub plugins: Vec<PluginUse>,
    /// Every switch of the local model, in order.
    pub switches: Vec<SwitchSummary>,
    /// Every ground-truth zone, in order.
    pub zones: Vec<ZoneSummary>,
    /// Right submodel selected, % of zone time.
    pub right_submodel_percent: f64,
    /// Largest force sent to the master, N.
    pub max_device_force: f64,
    /// Why the run ended early in its safe state, if it did.
    pub stop: Option<String>,
}

/// One plugin of the run (its `source` is redacted in snapshots).
pub use mmt_framework::report::PluginUse;

/// One switch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwitchSummary {
    /// Time, s.
    pub t: f64,
    /// detection, update, recall or estimation (§5.3.5, §5.2.4).
    pub mode: String,
    /// The submodel selected.
    pub submodel: String,
}

/// One ground-truth zone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ZoneSummary {
    /// Free, Surface or Cavity.
    pub zone: String,
    /// The submodel that is right here.
    pub submodel: String,
    /// Entry, s.
    pub from: f64,
    /// Exit, s.
    pub to: f64,
    /// C_t from the zone's entry, s (eq. 6.1); None: never converged.
    pub convergence_from_entry: Option<f64>,
    /// C_t from the system's own detection, s.
    pub convergence_from_detection: Option<f64>,
    /// Right submodel selected, % of the zone's time.
    pub right_submodel_percent: f64,
    /// NRMSE of rendered against measured force, x/y/z, % (eq. 6.2).
    pub nrmse_percent: [Option<f64>; 3],
    /// The map object the zone is on.
    pub object: Option<String>,
    /// The zone's submodel's parameters last rendered, by name.
    pub parameters: Vec<(String, f64)>,
    /// Parameter C_t from the zone's entry, s (see `mmt_framework::report::Zone`).
    pub parameter_convergence: Option<f64>,
    /// Rendered minus true mass, kg.
    pub mass_error: Option<f64>,
    /// Rendered minus true kinetic μ.
    pub friction_error: Option<f64>,
}

fn round(x: f64, step: f64) -> f64 {
    let r = (x / step).round() * step;
    // -0.0 and 0.1 + ε print differently on different machines; neither should.
    let digits = (-step.log10()).ceil().max(0.0) as usize;
    format!("{r:.digits$}").parse().unwrap_or(r) + 0.0
}

impl Summary {
    /// Summarises `records` of a run of `env` (plugins looked up in `registry`).
    pub fn of(
        name: &str,
        env: &Environment,
        registry: &Registry,
        records: &[TickRecord],
        wall_seconds: f64,
        stop: Option<String>,
    ) -> Summary {
        let ids: Vec<String> = env.system.submodels.iter().map(|s| s.id.clone()).collect();
        // The run built these submodels, so they build again; should one
        // not, the zones are still named, without parameters.
        let names = report_names(env, registry).unwrap_or_else(|_| Names {
            submodels: ids
                .iter()
                .map(|id| SubmodelNames {
                    id: id.clone(),
                    parameters: Vec::new(),
                })
                .collect(),
            objects: env.world.objects.iter().map(|o| o.id.clone()).collect(),
        });
        let r = report(name, &names, |z, o| env.true_submodel(z, o), records);
        let mut switches = Vec::new();
        for rec in records.iter().filter(|r| r.switched) {
            if let Some(sel) = rec.selection {
                switches.push(SwitchSummary {
                    t: round(rec.t, 1e-3),
                    mode: format!("{:?}", sel.mode).to_lowercase(),
                    submodel: ids
                        .get(sel.submodel as usize)
                        .cloned()
                        .unwrap_or_else(|| format!("#{}", sel.submodel)),
                });
            }
        }
        let zones = r
            .zones
            .iter()
            .map(|z| ZoneSummary {
                zone: z.zone.clone(),
                submodel: z.submodel.clone(),
                from: round(z.start, 1e-3),
                to: round(z.end, 1e-3),
                convergence_from_entry: z.convergence_from_entry.map(|c| round(c, 1e-3)),
                convergence_from_detection: z.convergence_from_detection.map(|c| round(c, 1e-3)),
                right_submodel_percent: round(100.0 * z.correct_fraction, 0.1),
                nrmse_percent: z.nrmse.map(|n| n.map(|n| round(100.0 * n, 0.1))),
                object: z.object.clone(),
                parameters: z
                    .parameters
                    .iter()
                    .map(|p| (p.name.clone(), round(p.value, 1e-3)))
                    .collect(),
                parameter_convergence: z.parameter_convergence.map(|c| round(c, 1e-3)),
                mass_error: z.mass_error.map(|e| round(e, 1e-3)),
                friction_error: z.friction_error.map(|e| round(e, 1e-3)),
            })
            .collect();
        Summary {
            environment: name.to_string(),
            seed: env.run.seed,
            ticks: records.len(),
            simulated_seconds: round(r.duration, 1e-3),
            wall_seconds,
            plugins: mmt_framework::report::plugins_used(env, registry),
            switches,
            zones,
            right_submodel_percent: round(100.0 * r.correct_fraction, 0.1),
            max_device_force: round(r.max_device_force, 1e-3),
            stop,
        }
    }

    /// The zone summaries of one kind (`"Free"`, `"Surface"`, `"Cavity"`).
    pub fn zones_of<'a>(&'a self, zone: &'a str) -> impl Iterator<Item = &'a ZoneSummary> + 'a {
        self.zones.iter().filter(move |z| z.zone == zone)
    }
}

#[cfg(test)]
mod tests {
    use super::round;

    #[test]
    fn rounding_is_to_the_step_and_never_negative_zero() {
        assert_eq!(round(0.123_456, 1e-3), 0.123);
        assert_eq!(round(36.849, 0.1), 36.8);
        assert_eq!(round(-0.000_4, 1e-3).to_string(), "0");
        assert_eq!(round(0.1 + 0.2, 0.1), 0.3);
    }
}
