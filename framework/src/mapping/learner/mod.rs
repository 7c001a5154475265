//! The remote site's map learner: contact events become map objects.
//!
//! Each tick the learner compares the force the robot exerts on the object
//! with what free space would take, `m̂ (a − g)` (eq. 4.3, the free
//! submodel's mass, held from before the contact): the difference is the
//! support the object meets. A support above `contact_force` that holds
//! for `debounce` ticks is a contact. Its direction says what was touched:
//! a surface below (or any surface, when cavities are not learned), or a
//! cavity's wall when it pushes sideways. The contact is then matched to the
//! map: a surface within a band of a plane of the same facing, a cavity's
//! column below its rim, or a given object within `correction` of it (so a
//! wrong map is corrected rather than doubled); otherwise a new object
//! begins. While the contact lasts its samples refine the object's fit
//! ([`PlaneFit`], [`CavityFit`]); when it ends, a surface that turns out to
//! be one already known (seen again from another place) is merged into it.
//!
//! Everything is reserved at configuration: the map holds at most its
//! prior plus [`MAX_LEARNED_OBJECTS`], and a contact beyond that is not
//! learned.

mod associate;
mod correction;
mod merge;
#[cfg(test)]
mod tests;

use super::fit::{CavityFit, PlaneFit};
use crate::geometry::Geometry;
use crate::map::{MapObject, SubmodelId, MAX_LEARNED_OBJECTS};
use crate::signals::{RemoteSample, Vec3, GRAVITY};

/// A support within this band of a learned plane is on it, m: the centre
/// of an object resting on a face lies on its plane to a fraction of a
/// millimetre, and crates 10 mm apart in height are two surfaces.
const PLANE_BAND: f64 = 0.003;
/// A support within this angle of a plane's normal may be on it, rad: a
/// friction coefficient up to 0.36 tilts it this far.
const FACING: f64 = 0.35;
/// Two learned planes this close in facing (rad) and height (m) whose
/// bounds meet are one surface.
const SAME_FACING: f64 = 0.09;
/// A support whose direction is within 45° of horizontal pushes sideways.
const SIDEWAYS: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// The object counts as still along the support below this speed, m/s: a
/// sample taken while it moves onto or off the surface is not one of it.
const STILL: f64 = 0.02;
/// An object in contact with a pocket's wall moving across faster than
/// this (m/s) ...
const SLIDING: f64 = 0.005;
/// ... within this of square to the wall's push (the cosine; friction up
/// to μ 0.3 tilts the push by 17°) slides along the wall: its direction is
/// the wall's.
const ALONG_WALL: f64 = 0.3;
/// A cavity's column is widened by this for matching, m.
const COLUMN_SLACK: f64 = 0.01;
/// How far the object must have gone down within its column (moving less
/// than [`COLUMN_DRIFT`] across) before a sideways contact counts as a
/// pocket's wall rather than a wall, m: an object is lowered into a
/// pocket, and brought to a wall across.
const DESCENT: f64 = 0.02;
/// Horizontal travel that begins a new column, m (more than a pocket's
/// play, less than a move to a wall).
const COLUMN_DRIFT: f64 = 0.03;
/// Ticks between two looks at the free mass estimate; it is trusted once
/// two looks in a row agree within [`MASS_SETTLED`].
const MASS_LOOK: usize = 100;
/// Relative change of the free mass estimate over [`MASS_LOOK`] ticks
/// below which it has settled.
const MASS_SETTLED: f64 = 0.02;
/// Looks after a contact within which the free estimate must come back to
/// the mass held through it; past them it is taken as it settles again.
const MASS_RETURN_LOOKS: usize = 50;

/// What the learner is built with (resolved from [`super::Learning`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LearnerArgs {
    /// The map the run begins with.
    pub prior: Vec<MapObject>,
    /// The submodel of learned planar surfaces.
    pub surface: SubmodelId,
    /// The submodel of learned cavities; `None`: sideways contacts are walls.
    pub cavity: Option<SubmodelId>,
    /// Support force that counts as contact, N.
    pub contact_force: f64,
    /// Ticks a contact or its end must hold.
    pub debounce: usize,
    /// Bounds of a learned surface beyond the points touched, m.
    pub margin: f64,
    /// How far from a given object a contact may correct it, m.
    pub correction: f64,
    /// Gripper mass, kg (its inertia is in the F/T reading, B.1).
    pub gripper_mass: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Fit {
    /// A given object not touched yet.
    Given,
    Plane(PlaneFit),
    Cavity(CavityFit),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    /// Begun, not fitted yet: not in the map.
    Pending,
    /// In the map.
    Live,
    /// Merged into another: sent as removed.
    Removed,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry {
    object: MapObject,
    /// The geometry the run began with (a given object), kept to correct.
    given: Option<Geometry>,
    fit: Fit,
    state: State,
    /// Learned or corrected: what the local site must be told.
    taught: bool,
}

/// The remote site's map learner.
#[derive(Clone, Debug)]
pub struct MapLearner {
    args: LearnerArgs,
    entries: Vec<Entry>,
    map: Vec<MapObject>,
    /// The free-space mass, held while in contact, kg.
    mass: Option<f64>,
    /// The free estimate at the last look, and ticks since it.
    look: (f64, usize),
    /// Looks since a contact ended while the free estimate has not yet come
    /// back to the mass held through it (`None`: it has).
    returning: Option<usize>,
    touching: bool,
    /// Ticks the raw contact state has disagreed with `touching`.
    run: usize,
    /// The entry the current contact teaches, and whether it pushed sideways.
    episode: Option<(usize, bool)>,
    /// Ticks the contact's direction has disagreed with its episode's.
    turned: usize,
    /// Where the object last went down in its column (faster than
    /// [`STILL`], and more down than across): where it went into a pocket,
    /// not where it was when it met a wall after moving across to it.
    descent_end: Vec3,
    /// The column the object is in: where it began or the object last went
    /// down in it (horizontally), and the highest it has been since it
    /// began, m.
    column: (Vec3, f64),
    /// The next entry a report carries.
    next: usize,
}

impl MapLearner {
    /// A learner beginning from `args.prior`.
    pub fn new(args: LearnerArgs) -> Self {
        let capacity = args.prior.len() + MAX_LEARNED_OBJECTS;
        let mut entries = Vec::with_capacity(capacity);
        entries.extend(args.prior.iter().map(|o| Entry {
            object: *o,
            given: Some(o.geometry),
            fit: Fit::Given,
            state: State::Live,
            taught: false,
        }));
        let mut map = Vec::with_capacity(capacity);
        map.extend_from_slice(&args.prior);
        MapLearner {
            args,
            entries,
            map,
            mass: None,
            look: (f64::NAN, 0),
            returning: None,
            touching: false,
            run: 0,
            episode: None,
            turned: 0,
            descent_end: Vec3::zeros(),
            column: (Vec3::repeat(f64::NAN), f64::NEG_INFINITY),
            next: 0,
        }
    }

    /// Every object id the map can hold is below this.
    pub fn capacity(&self) -> usize {
        self.args.prior.len() + MAX_LEARNED_OBJECTS
    }

    /// The map now: what the remote detectors see.
    pub fn map(&self) -> &[MapObject] {
        &self.map
    }

    /// The free-space mass the learner weighs supports with, kg: the free
    /// submodel's estimate once it has settled in free space, held through
    /// a contact (where that estimator fits the support as mass). `None`
    /// until it has settled.
    pub fn free_mass(&self) -> Option<f64> {
        self.mass
    }

    /// One tick's sample, with the free submodel's mass estimate (kg) if
    /// it has one. Returns true when the map changed. Allocates nothing.
    pub fn observe(&mut self, sample: &RemoteSample, free_mass: Option<f64>) -> bool {
        if !sample.is_finite() {
            return false;
        }
        let p = sample.position;
        let drift = (p.xy() - self.column.0.xy()).norm();
        let moved_across = drift.is_nan() || drift > COLUMN_DRIFT;
        let rose = moved_across || p.z >= self.column.1;
        // Going down (faster than STILL, more down than across) anchors the
        // column where the object goes down: a move across to a pocket's
        // wall after it stays in the column, wherever the approach began it.
        let v = sample.velocity;
        let descending = -v.z > STILL.max(v.xy().norm());
        if moved_across {
            self.column = (p, p.z);
        } else {
            self.column.1 = self.column.1.max(p.z);
            if descending {
                self.column.0 = p;
            }
        }
        let force = crate::sensor::object_force(sample, self.args.gripper_mass);
        let support = self
            .mass
            .map(|m| m * (sample.acceleration - GRAVITY) - force);
        let raw = support.filter(|s| s.norm() > self.args.contact_force);
        if raw.is_none() && !self.touching {
            // Free: the mass is the free estimate's once it has settled (an
            // initial guess off by 0.3 kg reads as a 3 N contact), and this
            // is where the object may have gone down into a pocket.
            self.look.1 += 1;
            // An estimator that ran on through the contact (`gating: All`)
            // fitted the support as mass, and comes back slowly: a look
            // pair within MASS_SETTLED while it does would take a mass
            // 15 % light, and free flight for a contact. The object's mass
            // did not change in the contact, so the held one stands until
            // the estimate is back to it.
            if let (Some(k), Some(m)) = (self.returning, self.mass) {
                let now = free_mass.filter(|m| m.is_finite()).unwrap_or(f64::NAN);
                if (now - m).abs() <= MASS_SETTLED * m.abs() {
                    self.returning = None;
                } else if self.look.1 >= MASS_LOOK {
                    self.look = (now, 0);
                    self.returning = (k + 1 < MASS_RETURN_LOOKS).then_some(k + 1);
                }
            } else if self.look.1 >= MASS_LOOK {
                let now = free_mass.filter(|m| m.is_finite()).unwrap_or(f64::NAN);
                let settled = (now - self.look.0).abs() <= MASS_SETTLED * now.abs();
                self.mass = if settled { Some(now) } else { None };
                self.look = (now, 0);
            } else if let (Some(m), Some(now)) = (self.mass, free_mass) {
                // Between looks, follow the settled estimate.
                if (now - m).abs() <= MASS_SETTLED * m.abs() {
                    self.mass = Some(now);
                }
            }
            if rose || descending {
                self.descent_end = p;
            }
        }
        if raw.is_some() == self.touching {
            self.run = 0;
        } else {
            self.run += 1;
            if self.run >= self.args.debounce {
                self.run = 0;
                self.touching = raw.is_some();
                if !self.touching {
                    self.returning = self.mass.map(|_| 0);
                    return self.end_contact();
                }
            }
        }
        let (Some(s), true) = (raw, self.touching) else {
            return false;
        };
        let push = s.normalize();
        // A pocket's wall, when cavities are learned and the object went
        // down into where it is; any other sideways push is a wall.
        let sideways =
            self.args.cavity.is_some() && push.z.abs() < SIDEWAYS && self.column.1 - p.z > DESCENT;
        match self.episode {
            Some((_, was)) if was != sideways => {
                self.turned += 1;
                // A floor pressed within a cavity teaches the cavity; any
                // other turn begins a new contact once it holds.
                if self.turned >= self.args.debounce && !self.floor_of_cavity(push) {
                    self.end_contact();
                    self.episode = self.associate(&p, &push, sideways).map(|i| (i, sideways));
                    self.turned = 0;
                }
            }
            Some(_) => self.turned = 0,
            None => {
                self.episode = self.associate(&p, &push, sideways).map(|i| (i, sideways));
            }
        }
        let Some((i, _)) = self.episode else {
            return false;
        };
        self.teach(i, &p, &sample.velocity, &push)
    }

    /// True when the current contact teaches a cavity and `push` holds the
    /// object up: its floor.
    fn floor_of_cavity(&self, push: Vec3) -> bool {
        matches!(
            self.episode.map(|(i, _)| &self.entries[i].fit),
            Some(Fit::Cavity(_))
        ) && push.z > SIDEWAYS
    }

    fn rebuild(&mut self) {
        self.map.clear();
        self.map.extend(
            self.entries
                .iter()
                .filter(|e| e.state == State::Live)
                .map(|e| e.object),
        );
    }

    /// The map object the next report carries: the learned and corrected
    /// objects in turn, a removed one as `Geometry::Free`.
    pub fn next_update(&mut self) -> Option<MapObject> {
        let n = self.entries.len();
        for k in 0..n {
            let i = (self.next + k) % n;
            let e = &self.entries[i];
            let update = match e.state {
                State::Live if e.taught => e.object,
                State::Removed => MapObject {
                    geometry: Geometry::Free,
                    ..e.object
                },
                _ => continue,
            };
            self.next = (i + 1) % n;
            return Some(update);
        }
        None
    }
}
