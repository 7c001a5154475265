//! `ree_selector` (§5.2.4), the reactive system's switch: every estimator
//! runs all the time; a submodel whose every channel has REE < 1 % over N
//! samples is selected and its θ averaged over the window is sent. The
//! selection is kept while it still satisfies the criterion (it must "remain
//! under it over a period of time", §5.2.4); when it no longer does, the
//! qualifying submodel with the lowest REE is selected. The reactive local model has no
//! map, so the submodel is placed at the virtual position, unbounded.

use crate::tracker::EstimateTracker;
use mmt_framework::geometry::{Geometry, Placement};
use mmt_framework::params::PluginConfig;
use mmt_framework::plugin::{
    PolicyArgs, PolicyInput, Selection, SubmodelId, SwitchMode, SwitchingPolicy,
};
use mmt_framework::registry::{Configure, PolicyFamily};
use serde::{Deserialize, Serialize};

/// Config of [`ReeSelector`]: none beyond the run's REE window and threshold.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
pub struct ReeSelectorConfig {}

/// The REE selector.
pub struct ReeSelector {
    tracker: EstimateTracker,
    submodels: usize,
    current: Option<SubmodelId>,
    bounds: crate::Bounds,
}

impl Configure<PolicyFamily> for ReeSelector {
    type Config = ReeSelectorConfig;
    fn configure(_: ReeSelectorConfig, args: &PolicyArgs) -> Result<Self, String> {
        Ok(ReeSelector {
            tracker: EstimateTracker::new(&args.channels, args.ree_window, args.ree_threshold),
            submodels: args.channels.len(),
            current: None,
            bounds: crate::Bounds::new(&args.ranges),
        })
    }
}

impl SwitchingPolicy for ReeSelector {
    fn decide(&mut self, input: &PolicyInput<'_>) -> Option<Selection> {
        for r in input.estimates {
            self.tracker.push(r);
        }
        if self.current.is_some_and(|c| self.tracker.satisfied(c)) {
            return None;
        }
        let best = (0..self.submodels as SubmodelId)
            .filter(|s| self.tracker.satisfied(*s))
            // An estimate outside its physical range (m < 0, μ = −155) is
            // not a candidate, however small its error.
            .filter(|s| self.bounds.contains(*s, &self.tracker.mean_theta(*s)))
            .min_by(|a, b| {
                self.tracker
                    .ree(*a)
                    .unwrap_or(1.0)
                    .total_cmp(&self.tracker.ree(*b).unwrap_or(1.0))
            })?;
        if Some(best) == self.current {
            return None;
        }
        self.current = Some(best);
        Some(Selection {
            submodel: best,
            theta: self.tracker.mean_theta(best),
            placement: Placement {
                geometry: Geometry::Free,
                anchor: input.position,
            },
            mode: SwitchMode::Estimation,
        })
    }
}

mmt_framework::register_plugin!(
    PolicyFamily,
    "ree_selector",
    ReeSelector,
    "reactive switch: the submodel whose estimators satisfy REE < threshold over N samples (§5.2.4)"
);
