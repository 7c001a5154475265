//! What the policy tests share: a free space (θ = [m]) and a table
//! (θ = [m, μ], μ in [0, 2]), as the built-ins declare them.

use mmt_framework::geometry::{Geometry, Plane};
use mmt_framework::plugin::{MapObject, PolicyArgs};
use mmt_framework::signals::{Vec2, Vec3};

/// The policies' arguments: one table, REE over 10 samples below 0.5.
pub fn args() -> PolicyArgs {
    PolicyArgs {
        rate_hz: 1000.0,
        map: vec![MapObject {
            object: 0,
            submodel: 1,
            geometry: Geometry::Plane(Plane::horizontal(
                Vec3::new(0.5, 0.0, 0.04),
                Vec2::new(0.4, 0.3),
            )),
        }],
        map_capacity: 1,
        initial: vec![vec![0.5], vec![0.5, 0.4]],
        channels: vec![3, 2],
        channel_names: vec![vec!["x", "y", "z"], vec!["x", "y"]],
        parameters: vec![vec!["m"], vec!["m", "mu"]],
        ranges: vec![
            vec![(0.0, f64::INFINITY)],
            vec![(0.0, f64::INFINITY), (0.0, 2.0)],
        ],
        free_submodel: 0,
        ree_window: 10,
        ree_threshold: 0.5,
        detectors: (1, 1),
    }
}
