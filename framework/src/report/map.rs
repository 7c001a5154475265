//! The map section of a run's report: the map the run began with (given,
//! perceived, or wrong by a declared error) and the map touch left it with,
//! each scored against the world, the objects touch learned, and the world
//! objects touch found away from where the given map held them.

use crate::config::Environment;
use crate::mapping::{after_touch, faults, learned_from, score, world_fragment, MapReport};
use crate::record::TickRecord;

/// The map section of the run of `env` that recorded `records`, when the
/// map was learned or begins other than the world's exact geometry.
pub fn map_report(env: &Environment, records: &[TickRecord]) -> Option<MapReport> {
    let map = &env.system.map;
    let inexact = map.perception.is_some() || !map.errors.is_empty();
    if !(map.learned() || inexact) {
        return None;
    }
    let prior = map.prior(&env.world, env.run.seed, |id| env.submodel_index(id));
    let learned = learned_from(records);
    let after = score(&after_touch(&prior, records), &env.world);
    let bound = map.learn.as_ref().map_or(0.0, |l| l.correction);
    let id = |s: u16| {
        env.system
            .submodels
            .get(s as usize)
            .map_or_else(|| s.to_string(), |e| e.id.clone())
    };
    Some(MapReport {
        given: score(&prior, &env.world),
        faults: if map.learned() {
            faults(&after, prior.len(), bound)
        } else {
            Vec::new()
        },
        after,
        objects: score(&learned, &env.world),
        fragment: world_fragment(&learned, env.world.grasped.size, id),
        truth: env.world.map(|id| env.submodel_index(id)),
        learned,
    })
}
