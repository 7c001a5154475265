//! Which regime the grasped object is physically in (the ground truth every
//! report is scored against), from where its centre is and which world
//! objects carried force on it in the last step. One rule for every
//! simulated rig, so that the rapier and the MuJoCo rigs are scored alike.

use mmt_framework::geometry::Geometry;
use mmt_framework::plugin::{GroundTruth, ObjectId, TrueZone};
use mmt_framework::signals::Vec3;

/// Lateral slack when deciding that the object is inside a cavity's column, m.
const CAVITY_SLACK: f64 = 0.002;

/// How far the object must rise off a surface it rested on before the
/// truth counts it as lifted, m: an object that hops 0.6 mm for 60 ms on
/// landing (a heavy one set down under a spring-held hand) has not left
/// the table.
const SEPARATION: f64 = 0.002;

/// The truth's judge: the world's constraint geometry for the object's
/// centre, and the surface the object last rested on.
#[derive(Clone, Debug)]
pub struct ZoneJudge {
    geometry: Vec<Geometry>,
    resting: Option<ObjectId>,
}

impl ZoneJudge {
    /// A judge over `geometry`, one entry per world object (by [`ObjectId`]).
    pub fn new(geometry: Vec<Geometry>) -> Self {
        ZoneJudge {
            geometry,
            resting: None,
        }
    }

    /// The regime after a step in which the object's centre ended at `p`
    /// and the objects `touching` (each once, in any order) carried force
    /// on it.
    ///
    /// Inside a pocket's column and below its rim is the cavity; one
    /// surface touched is that surface; anything else touched (two objects,
    /// a cavity block from outside its pocket) is a transition; nothing
    /// touched is free space, but for a hop of less than [`SEPARATION`]
    /// off the surface it rested on.
    pub fn judge(&mut self, p: &Vec3, touching: &[ObjectId]) -> (TrueZone, Option<ObjectId>) {
        let zone = self.classify(p, touching);
        self.resting = match zone {
            (TrueZone::Surface, o) => o,
            _ => None,
        };
        zone
    }

    fn classify(&self, p: &Vec3, touching: &[ObjectId]) -> (TrueZone, Option<ObjectId>) {
        for (i, g) in self.geometry.iter().enumerate() {
            if let Geometry::Cavity(c) = g {
                if c.in_column(p, CAVITY_SLACK) && p.z < c.top {
                    return (TrueZone::Cavity, Some(i as ObjectId));
                }
            }
        }
        let Some(&object) = touching.first() else {
            let hopping = self
                .resting
                .filter(|&o| match self.geometry.get(o as usize) {
                    Some(Geometry::Plane(plane)) => {
                        plane.within_bounds(p) && plane.local_position(p).z < SEPARATION
                    }
                    _ => false,
                });
            return match hopping {
                Some(o) => (TrueZone::Surface, Some(o)),
                None => (TrueZone::Free, None),
            };
        };
        match self.geometry.get(object as usize) {
            Some(Geometry::Plane(_)) if touching.len() == 1 => (TrueZone::Surface, Some(object)),
            _ => (TrueZone::Transition, Some(object)),
        }
    }
}

/// The ground truth of a judged regime: the grasped object's true `mass`
/// and the touched object's `(μk, μs)` as the engine applies them
/// (`friction`, by [`ObjectId`]; none in free space).
pub fn ground_truth(
    (zone, object): (TrueZone, Option<ObjectId>),
    mass: f64,
    friction: &[(f64, f64)],
) -> GroundTruth {
    let (mu_k, mu_s) = object
        .and_then(|o| friction.get(o as usize).copied())
        .unwrap_or((0.0, 0.0));
    GroundTruth {
        zone,
        object,
        mass,
        kinetic_friction: mu_k,
        static_friction: mu_s,
    }
}
