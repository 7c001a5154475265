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

use super::fit::{CavityFit, PlaneFit};
use crate::geometry::{Cavity, Geometry, Plane};
use crate::plugin::{MapObject, ObjectId, SubmodelId, MAX_LEARNED_OBJECTS};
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
            if self.look.1 >= MASS_LOOK {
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

    /// The entry a contact at `p` pushing along `push` teaches: one it
    /// matches, or a new one (`None` when the map is full).
    fn associate(&mut self, p: &Vec3, push: &Vec3, sideways: bool) -> Option<usize> {
        let correction = self.args.correction;
        let live = |e: &&Entry| e.state != State::Removed;
        let found = self
            .entries
            .iter()
            .enumerate()
            .filter(|(_, e)| live(e))
            .find(|(_, e)| {
                let slack = if e.taught || e.given.is_none() {
                    COLUMN_SLACK
                } else {
                    correction
                };
                let cavity = match (e.object.geometry, e.fit) {
                    (_, Fit::Cavity(f)) => Some(f.cavity()),
                    (Geometry::Cavity(c), _) => Some(Some(c)),
                    _ => None,
                };
                match (e.object.geometry, cavity) {
                    (_, Some(c)) if self.args.cavity.is_some() => {
                        // A cavity's floor, or a wall of it.
                        c.is_some_and(|c| {
                            c.in_column(p, slack)
                                && p.z < c.top + slack
                                && (sideways || push.z > SIDEWAYS)
                        })
                    }
                    (Geometry::Plane(plane), _) if !sideways => {
                        let band = if e.taught || e.given.is_none() {
                            PLANE_BAND
                        } else {
                            correction
                        };
                        let l = plane.local_position(p);
                        // A learned surface is as large as a contact in its
                        // plane shows it to be: the table touched again at its
                        // other end is the same table (two separate surfaces of
                        // one height and facing are learned as one). A given
                        // one keeps its bounds.
                        let within = e.given.is_none()
                            || (l.x.abs() < plane.half_extents.x + self.args.margin
                                && l.y.abs() < plane.half_extents.y + self.args.margin);
                        plane.normal.angle(push) < FACING && l.z.abs() < band && within
                    }
                    _ => false,
                }
            });
        if let Some((i, _)) = found {
            return Some(i);
        }
        if self.entries.len() >= self.capacity() {
            return None;
        }
        let (submodel, fit) = match (sideways, self.args.cavity) {
            (true, Some(c)) => (c, Fit::Cavity(CavityFit::new(self.descent_end.xy()))),
            _ => (self.args.surface, Fit::Plane(PlaneFit::default())),
        };
        self.entries.push(Entry {
            object: MapObject {
                object: self.entries.len() as ObjectId,
                submodel,
                geometry: Geometry::Free,
            },
            given: None,
            fit,
            state: State::Pending,
            taught: false,
        });
        Some(self.entries.len() - 1)
    }

    /// Adds a contact sample to entry `i`; true when the map changed.
    fn teach(&mut self, i: usize, p: &Vec3, v: &Vec3, push: &Vec3) -> bool {
        let (margin, debounce) = (self.args.margin, self.args.debounce);
        let e = &mut self.entries[i];
        if e.fit == Fit::Given {
            e.fit = match e.object.geometry {
                Geometry::Cavity(c) => {
                    Fit::Cavity(CavityFit::with_yaw(self.descent_end.xy(), c.yaw))
                }
                _ => Fit::Plane(PlaneFit::default()),
            };
        }
        let geometry = match &mut e.fit {
            Fit::Plane(fit) => {
                if v.dot(push).abs() > STILL {
                    return false;
                }
                fit.add(p, push);
                let n = fit.samples();
                // Refit as the first samples come, then every tenth.
                if n < debounce || (n > 2 * debounce && n % 10 != 0) {
                    return false;
                }
                let Some(plane) = fit.plane(margin) else {
                    return false;
                };
                Geometry::Plane(match e.given {
                    Some(Geometry::Plane(given)) => corrected(&given, &plane),
                    _ => plane,
                })
            }
            Fit::Cavity(fit) => {
                if push.z > SIDEWAYS {
                    fit.floor(p);
                } else if push.z.abs() < SIDEWAYS {
                    let across = Vec3::new(push.x, push.y, 0.0).normalize();
                    let slide = Vec3::new(v.x, v.y, 0.0);
                    let sliding = (slide.norm() > SLIDING
                        && slide.normalize().dot(&across).abs() < ALONG_WALL)
                        .then_some(slide);
                    fit.wall_rising(p, &across, v.z > STILL, sliding);
                }
                let Some(c) = fit.cavity() else {
                    return false;
                };
                Geometry::Cavity(match e.given {
                    Some(Geometry::Cavity(given)) => corrected_cavity(&given, &c, fit.floor_felt()),
                    _ => c,
                })
            }
            Fit::Given => return false,
        };
        let first = e.state == State::Pending;
        e.object.geometry = geometry;
        e.state = State::Live;
        e.taught = true;
        if first {
            if let Geometry::Cavity(c) = geometry {
                self.absorb_floor(i, &c);
            }
        }
        self.rebuild();
        true
    }

    /// Learned surfaces inside a new cavity's pocket were its floor, felt
    /// before a wall told what it was.
    fn absorb_floor(&mut self, cavity: usize, c: &crate::geometry::Cavity) {
        for (j, e) in self.entries.iter_mut().enumerate() {
            if let (false, None, Geometry::Plane(plane)) = (j == cavity, e.given, e.object.geometry)
            {
                if c.in_column(&plane.origin, COLUMN_SLACK) && plane.origin.z < c.top {
                    e.state = State::Removed;
                }
            }
        }
    }

    /// The contact ended: the surface it taught is merged into one it turns
    /// out to be. True when the map changed.
    fn end_contact(&mut self) -> bool {
        let Some((i, _)) = self.episode.take() else {
            return false;
        };
        self.turned = 0;
        if let Fit::Cavity(mut fit) = self.entries[i].fit {
            fit.released();
            let e = &mut self.entries[i];
            e.fit = Fit::Cavity(fit);
            let (Some(c), State::Live) = (fit.cavity(), e.state) else {
                return false;
            };
            e.object.geometry = Geometry::Cavity(match e.given {
                Some(Geometry::Cavity(given)) => corrected_cavity(&given, &c, fit.floor_felt()),
                _ => c,
            });
            self.rebuild();
            return true;
        }
        let (Fit::Plane(fit), Geometry::Plane(plane), State::Live) = (
            self.entries[i].fit,
            self.entries[i].object.geometry,
            self.entries[i].state,
        ) else {
            return false;
        };
        let same = self.entries.iter().enumerate().find(|(j, e)| {
            *j != i
                && e.state == State::Live
                && matches!(e.fit, Fit::Plane(_))
                && matches!(e.object.geometry, Geometry::Plane(q) if same_surface(&plane, &q))
        });
        let Some((j, _)) = same else {
            return false;
        };
        // The older keeps its id (and with it what the policy stored).
        let (keep, drop) = (i.min(j), i.max(j));
        if self.entries[drop].given.is_some() {
            return false;
        }
        let Fit::Plane(other) = self.entries[j].fit else {
            return false;
        };
        let mut merged = fit;
        merged.merge(&other);
        let Some(plane) = merged.plane(self.args.margin) else {
            return false;
        };
        let keep_entry = &mut self.entries[keep];
        keep_entry.fit = Fit::Plane(merged);
        keep_entry.object.geometry = Geometry::Plane(match keep_entry.given {
            Some(Geometry::Plane(given)) => corrected(&given, &plane),
            _ => plane,
        });
        self.entries[drop].state = State::Removed;
        self.rebuild();
        true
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

/// A given surface moved onto the one touched: the fitted normal and
/// height, the given extents (touch sees only the part stroked).
fn corrected(given: &Plane, fitted: &Plane) -> Plane {
    let n = fitted.normal;
    let t = given.tangent - n * n.dot(&given.tangent);
    let tangent = if t.norm() > 1e-9 {
        t.normalize()
    } else {
        fitted.tangent
    };
    let origin = given.origin - n * fitted.local_position(&given.origin).z;
    Plane {
        origin,
        normal: n,
        tangent,
        half_extents: given.half_extents,
    }
}

/// A given cavity moved onto the walls touched: the fitted column; its
/// depth moved with the floor when the floor was felt, else the given one
/// (touch does not find a rim, and a given map knows it).
fn corrected_cavity(given: &Cavity, fitted: &Cavity, floor_felt: bool) -> Cavity {
    let shift = if floor_felt {
        fitted.floor - given.floor
    } else {
        0.0
    };
    Cavity {
        centre: fitted.centre,
        clearance: fitted.clearance,
        top: given.top + shift,
        floor: given.floor + shift,
        yaw: given.yaw,
    }
}

/// Two planes of one surface: the same facing and height, bounds that meet.
fn same_surface(a: &Plane, b: &Plane) -> bool {
    let reach = |p: &Plane, q: &Plane| {
        let l = p.local_position(&q.origin);
        l.x.abs() < p.half_extents.x + q.half_extents.x.max(q.half_extents.y)
            && l.y.abs() < p.half_extents.y + q.half_extents.x.max(q.half_extents.y)
    };
    a.normal.angle(&b.normal) < SAME_FACING
        && a.local_position(&b.origin).z.abs() < PLANE_BAND
        && reach(a, b)
}

/// Applies a map update from a report to the local site's `map`, which
/// holds at most `capacity` objects: replaced by id, added, or (as
/// `Geometry::Free`) removed. Allocates nothing within the capacity.
pub fn apply_update(map: &mut Vec<MapObject>, update: &MapObject, capacity: usize) {
    let at = map.iter().position(|m| m.object == update.object);
    match (at, update.geometry) {
        (Some(i), Geometry::Free) => {
            map.remove(i);
        }
        (Some(i), _) => map[i] = *update,
        (None, Geometry::Free) => {}
        (None, _) if map.len() < capacity => map.push(*update),
        (None, _) => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::Vec2;

    fn args(prior: Vec<MapObject>) -> LearnerArgs {
        LearnerArgs {
            prior,
            surface: 1,
            cavity: Some(2),
            contact_force: 1.5,
            debounce: 5,
            margin: 0.02,
            correction: 0.05,
            gripper_mass: 0.0,
        }
    }

    /// A still object of `m` kg at `p` held with `support` N from outside.
    fn sample(p: Vec3, m: f64, support: Vec3) -> RemoteSample {
        let force = m * -GRAVITY - support;
        RemoteSample {
            t: 0.0,
            position: p,
            velocity: Vec3::zeros(),
            acceleration: Vec3::zeros(),
            wrench: crate::signals::Wrench {
                force,
                torque: Vec3::zeros(),
            },
        }
    }

    /// A free 0.35 kg object at `p` moving at `v`.
    fn moving(p: Vec3, v: Vec3) -> RemoteSample {
        RemoteSample {
            velocity: v,
            ..sample(p, 0.35, Vec3::zeros())
        }
    }

    /// Holds a still 0.35 kg object at `p` against `support` for 50 ticks.
    fn press(l: &mut MapLearner, p: Vec3, support: Vec3) {
        for _ in 0..50 {
            l.observe(&sample(p, 0.35, support), Some(0.35));
        }
    }

    #[test]
    fn a_stroke_on_a_table_becomes_a_plane_at_its_height_and_a_revisit_matches_it() {
        let mut l = MapLearner::new(args(Vec::new()));
        for _ in 0..250 {
            assert!(!l.observe(
                &sample(Vec3::new(0.3, 0.0, 0.3), 0.35, Vec3::zeros()),
                Some(0.35)
            ));
        }
        for k in 0..200 {
            let p = Vec3::new(0.3 + k as f64 * 1e-3, (k as f64 / 20.0).sin() * 0.02, 0.04);
            l.observe(&sample(p, 0.35, Vec3::new(0.0, 0.0, 3.4)), Some(0.0));
        }
        let [MapObject {
            geometry: Geometry::Plane(plane),
            submodel: 1,
            object: 0,
        }] = l.map()
        else {
            panic!("{:?}", l.map())
        };
        assert!(plane.normal.angle(&Vec3::z()) < 1e-6);
        assert!((plane.origin.z - 0.04).abs() < 1e-9);
        // Lift off, then touch down again further along: the same object.
        for _ in 0..250 {
            l.observe(
                &sample(Vec3::new(0.5, 0.0, 0.2), 0.35, Vec3::zeros()),
                Some(0.35),
            );
        }
        press(
            &mut l,
            Vec3::new(0.51, 0.01, 0.0401),
            Vec3::new(0.0, 0.0, 3.0),
        );
        assert_eq!(l.map().len(), 1, "{:?}", l.map());
        assert_eq!(l.next_update().map(|m| m.object), Some(0));
    }

    #[test]
    fn a_wrong_given_table_is_moved_onto_the_touched_one() {
        let given = MapObject {
            object: 0,
            submodel: 1,
            geometry: Geometry::Plane(Plane::horizontal(
                Vec3::new(0.5, 0.0, 0.06),
                Vec2::new(0.4, 0.3),
            )),
        };
        let mut l = MapLearner::new(args(vec![given]));
        for _ in 0..250 {
            l.observe(
                &sample(Vec3::new(0.3, 0.0, 0.3), 0.35, Vec3::zeros()),
                Some(0.35),
            );
        }
        assert_eq!(l.next_update(), None, "nothing taught yet");
        for k in 0..100 {
            let p = Vec3::new(0.3 + k as f64 * 1e-3, 0.0, 0.04);
            l.observe(&sample(p, 0.35, Vec3::new(0.0, 0.0, 3.4)), Some(0.35));
        }
        let [MapObject {
            geometry: Geometry::Plane(plane),
            object: 0,
            ..
        }] = l.map()
        else {
            panic!("{:?}", l.map())
        };
        assert!((plane.origin.z - 0.04).abs() < 1e-9);
        assert_eq!(
            plane.half_extents,
            Vec2::new(0.4, 0.3),
            "the given extents are kept"
        );
    }

    #[test]
    fn walls_below_a_rim_make_a_cavity_and_the_floor_felt_before_them_is_absorbed() {
        let mut l = MapLearner::new(args(Vec::new()));
        let at = |x: f64, y: f64, z: f64| Vec3::new(x, y, z);
        for _ in 0..250 {
            l.observe(&sample(at(0.55, 0.2, 0.2), 0.35, Vec3::zeros()), Some(0.35));
        }
        press(&mut l, at(0.55, 0.2, 0.11), Vec3::new(0.0, 0.0, 3.4));
        assert!(matches!(
            l.map(),
            [MapObject {
                geometry: Geometry::Plane(_),
                ..
            }]
        ));
        press(&mut l, at(0.551, 0.2, 0.115), Vec3::new(-3.0, 0.0, 0.0));
        let [MapObject {
            geometry: Geometry::Cavity(c),
            submodel: 2,
            ..
        }] = l.map()
        else {
            panic!("{:?}", l.map())
        };
        assert!((c.centre.x - 0.55).abs() < 1e-9 && (c.clearance.x - 0.001).abs() < 1e-9);
        let updates: Vec<_> = (0..2).filter_map(|_| l.next_update()).collect();
        assert!(
            updates.iter().any(|u| u.geometry == Geometry::Free),
            "{updates:?}"
        );
        let mut local = Vec::with_capacity(4);
        for u in &updates {
            apply_update(&mut local, u, 4);
        }
        assert_eq!(local.len(), 1);
    }

    #[test]
    fn a_sideways_push_is_a_pocket_wall_after_a_descent_and_a_wall_after_coming_across() {
        let mut l = MapLearner::new(args(Vec::new()));
        // Across to a wall at y = -0.18 (the object's centre), then pushed into it.
        for k in 0..300 {
            let p = Vec3::new(0.38, -0.10 - 0.08 * (k as f64 / 300.0), 0.16);
            l.observe(&sample(p, 0.35, Vec3::zeros()), Some(0.35));
        }
        for k in 0..100 {
            let p = Vec3::new(0.38 + k as f64 * 1e-3, -0.18, 0.16);
            l.observe(&sample(p, 0.35, Vec3::new(0.0, 3.0, 0.0)), Some(0.35));
        }
        let [MapObject {
            geometry: Geometry::Plane(wall),
            submodel: 1,
            ..
        }] = l.map()
        else {
            panic!("a wall: {:?}", l.map())
        };
        assert!(wall.normal.angle(&Vec3::y()) < 1e-6, "{wall:?}");
        // Lowered 60 mm into a pocket, then pushed into its +x wall.
        for k in 0..300 {
            let p = Vec3::new(0.55, 0.2, 0.18 - 0.06 * (k as f64 / 300.0));
            l.observe(&sample(p, 0.35, Vec3::zeros()), Some(0.35));
        }
        press(
            &mut l,
            Vec3::new(0.551, 0.2, 0.12),
            Vec3::new(-3.0, 0.0, 0.0),
        );
        assert!(
            matches!(
                l.map(),
                [
                    _,
                    MapObject {
                        geometry: Geometry::Cavity(_),
                        submodel: 2,
                        ..
                    }
                ]
            ),
            "{:?}",
            l.map()
        );
    }

    #[test]
    fn a_pocket_is_mirrored_about_where_the_object_went_down_not_where_it_met_a_wall() {
        let mut l = MapLearner::new(args(Vec::new()));
        // Lowered at 30 mm/s into a pocket centred on x = 0.55 with 2 mm
        // of play a side ...
        for k in 0..3000 {
            let p = Vec3::new(0.55, 0.2, 0.2 - 0.03 * k as f64 * 1e-3);
            l.observe(&moving(p, Vec3::new(0.0, 0.0, -0.03)), Some(0.35));
        }
        // ... then moved across to its +x wall at 10 mm/s, sagging 1.5 mm
        // on the way, and pushed into it.
        for k in 0..200 {
            let s = k as f64 / 200.0;
            let p = Vec3::new(0.55 + 0.002 * s, 0.2, 0.11 - 0.0015 * s);
            l.observe(&moving(p, Vec3::new(0.01, 0.0, -0.0075)), Some(0.35));
        }
        press(
            &mut l,
            Vec3::new(0.552, 0.2, 0.1085),
            Vec3::new(-3.0, 0.0, 0.0),
        );
        let [MapObject {
            geometry: Geometry::Cavity(c),
            ..
        }] = l.map()
        else {
            panic!("{:?}", l.map())
        };
        // The wall not felt (-x) is mirrored about x = 0.55: at 0.548, not
        // at 0.552 as it would be about where the wall was met.
        assert!((c.centre.x - 0.55).abs() < 1e-6, "{c:?}");
        assert!((c.clearance.x - 0.002).abs() < 1e-6, "{c:?}");
        assert!((c.centre.y - 0.2).abs() < 1e-6, "{c:?}");
    }

    #[test]
    fn a_pocket_approached_on_a_slant_is_a_pocket_when_its_wall_is_met_across() {
        let mut l = MapLearner::new(args(Vec::new()));
        // Down a slant onto the pocket's axis (x = 0.55): columns begin
        // every 30 mm across it, the last at x = 0.52 ...
        for k in 0..=1000 {
            let s = k as f64 / 1000.0;
            let p = Vec3::new(0.46 + 0.09 * s, 0.2, 0.3 - 0.08 * s);
            l.observe(&moving(p, Vec3::new(0.05, 0.0, -0.04)), Some(0.35));
        }
        // ... straight down into it, then 1.5 mm across to its +x wall,
        // more than 30 mm from where the slant's last column began.
        for k in 0..3000 {
            let p = Vec3::new(0.55, 0.2, 0.22 - 0.03 * k as f64 * 1e-3);
            l.observe(&moving(p, Vec3::new(0.0, 0.0, -0.03)), Some(0.35));
        }
        for k in 0..150 {
            let p = Vec3::new(0.55 + 1e-5 * k as f64, 0.2, 0.13);
            l.observe(&moving(p, Vec3::new(0.01, 0.0, 0.0)), Some(0.35));
        }
        press(
            &mut l,
            Vec3::new(0.5515, 0.2, 0.13),
            Vec3::new(-3.0, 0.0, 0.0),
        );
        assert!(
            matches!(
                l.map(),
                [MapObject {
                    geometry: Geometry::Cavity(_),
                    submodel: 2,
                    ..
                }]
            ),
            "a pocket, not a wall: {:?}",
            l.map()
        );
    }

    #[test]
    fn an_unsettled_mass_is_no_contact() {
        // The free estimate still moving from its initial 0.5 kg toward 0.8.
        let mut l = MapLearner::new(args(Vec::new()));
        for k in 0..400 {
            let m = 0.5 + 0.3 * (k as f64 / 400.0);
            l.observe(
                &sample(Vec3::new(0.3, 0.0, 0.3), 0.8, Vec3::zeros()),
                Some(m),
            );
        }
        assert!(l.map().is_empty(), "{:?}", l.map());
    }

    #[test]
    fn no_mass_yet_no_contact() {
        let mut l = MapLearner::new(args(Vec::new()));
        for _ in 0..50 {
            assert!(!l.observe(
                &sample(Vec3::new(0.3, 0.0, 0.04), 0.35, Vec3::z() * 3.0),
                None
            ));
        }
        assert!(l.map().is_empty());
    }
}
