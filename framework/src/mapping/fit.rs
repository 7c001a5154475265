//! Fits of learned map objects from contact samples: positions of the
//! grasped object's centre (world frame) and the direction of the support
//! force the object felt there.

use crate::geometry::{face_tangent, Cavity, Plane};
use crate::signals::{Vec2, Vec3};
use nalgebra::{Matrix3, SymmetricEigen};

/// Spread of the touched points (standard deviation along a direction, m)
/// above which the direction is taken to lie in the surface.
const IN_PLANE_SPREAD: f64 = 0.003;

/// A planar surface fitted to the object's centre positions in contact: the
/// plane of the centre (as [`Plane`] holds it), its normal from the
/// positions where they span the surface and from the support force where
/// they do not.
///
/// Where the points spread in two directions the normal is the direction of
/// least spread (total least squares). Along a single stroke, the support
/// force's mean direction fixes the rest, made orthogonal to the stroke:
/// the friction that tilts the force lies along the stroke, so it drops out.
/// With no spread at all (a press in one place), the force's direction is
/// the normal, tilted by whatever friction there was.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneFit {
    count: f64,
    sum: Vec3,
    outer: Matrix3<f64>,
    push: Vec3,
    min: Vec3,
    max: Vec3,
}

impl Default for PlaneFit {
    fn default() -> Self {
        PlaneFit {
            count: 0.0,
            sum: Vec3::zeros(),
            outer: Matrix3::zeros(),
            push: Vec3::zeros(),
            min: Vec3::repeat(f64::INFINITY),
            max: Vec3::repeat(f64::NEG_INFINITY),
        }
    }
}

impl PlaneFit {
    /// Adds a contact at `p` with the support force's unit direction `push`.
    pub fn add(&mut self, p: &Vec3, push: &Vec3) {
        self.count += 1.0;
        self.sum += p;
        self.outer += p * p.transpose();
        self.push += push;
        self.min = self.min.inf(p);
        self.max = self.max.sup(p);
    }

    /// Samples added.
    pub fn samples(&self) -> usize {
        self.count as usize
    }

    /// Both fits' samples as one.
    pub fn merge(&mut self, other: &PlaneFit) {
        self.count += other.count;
        self.sum += other.sum;
        self.outer += other.outer;
        self.push += other.push;
        self.min = self.min.inf(&other.min);
        self.max = self.max.sup(&other.max);
    }

    /// The fitted plane, its bounds the points' box seen from the plane
    /// widened by `margin` on every side; `None` before any sample.
    pub fn plane(&self, margin: f64) -> Option<Plane> {
        if self.count < 1.0 || self.push.norm() < 1e-12 {
            return None;
        }
        let mean = self.sum / self.count;
        let covariance = self.outer / self.count - mean * mean.transpose();
        let eigen = SymmetricEigen::new(covariance);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let spread = |i: usize| eigen.eigenvalues[order[i]].max(0.0).sqrt() > IN_PLANE_SPREAD;
        let axis = |i: usize| eigen.eigenvectors.column(order[i]).into_owned();
        let push = self.push.normalize();
        let normal = if spread(0) && spread(1) {
            let n = axis(2);
            if n.dot(&push) < 0.0 {
                -n
            } else {
                n
            }
        } else if spread(0) {
            let d = axis(0);
            let n = push - d * d.dot(&push);
            if n.norm() < 1e-9 {
                push
            } else {
                n.normalize()
            }
        } else {
            push
        };
        // A face close to level takes world x into it as its tangent: the
        // level edge of a face tilted by a hundredth of a degree points
        // anywhere, and the bounds (the points' box seen from the face)
        // are tightest along the world axes.
        let tangent = if normal.z.abs() > 0.9 {
            (Vec3::x() - normal * normal.x).normalize()
        } else {
            face_tangent(&normal, 0.0)
        };
        let bitangent = normal.cross(&tangent);
        // The box's corners seen from the plane bound the points in it.
        let (mut lo, mut hi) = (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY));
        for corner in 0..8 {
            let pick = |axis: usize| {
                if corner >> axis & 1 == 1 {
                    self.max[axis]
                } else {
                    self.min[axis]
                }
            };
            let c = Vec3::new(pick(0), pick(1), pick(2)) - mean;
            let uv = Vec2::new(c.dot(&tangent), c.dot(&bitangent));
            lo = lo.inf(&uv);
            hi = hi.sup(&uv);
        }
        let centre = (lo + hi) / 2.0;
        Some(Plane {
            origin: mean + tangent * centre.x + bitangent * centre.y,
            normal,
            tangent,
            half_extents: (hi - lo) / 2.0 + Vec2::repeat(margin),
        })
    }
}

/// How far above the highest wall contact a learned cavity's upper limit
/// lies, m. Touch does not find a pocket's rim when the object goes in
/// straight; the object's centre was below it at every wall contact, and
/// this much is allowed for the part of the wall above. Too high, the
/// cavity's zone is left a little late; too low, the object is taken out
/// of the pocket while still in it.
pub const RIM_ABOVE_WALL_CONTACT: f64 = 0.01;

/// How far below the lowest point reached a learned cavity's floor lies
/// while the floor was not felt, m.
pub const FLOOR_BELOW_REACH: f64 = 0.005;

/// An object that went in this close to the wall it then felt (m) went in
/// against it: its mirror shows no travel.
const ENTERED_AGAINST: f64 = 1e-4;

/// A cavity fitted to wall contacts below its rim (its axis world z, its
/// walls across the pocket's own x and y, turned by a yaw learned from the
/// object sliding along them): each wall felt is where the object's centre was when
/// the wall pushed it back; a wall not felt is inferred from the one felt
/// across the pocket ([`CavityFit::cavity`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CavityFit {
    /// Where the object went down into the pocket, horizontally, world, m.
    entry: Vec2,
    /// The pocket's yaw when it is given, not learned, rad.
    given_yaw: Option<f64>,
    /// Sum of `(cos 4φ, sin 4φ)` over the directions `φ` the object slid
    /// in along a wall: the four walls, 90° apart, agree on it.
    facing: Vec2,
    /// Per pocket axis (x, y): the contact farthest out on the wall on the
    /// negative side and on the positive side, world xy of the centre, m.
    walls: [[Option<Vec2>; 2]; 2],
    /// Highest centre height at a wall contact, m.
    highest: f64,
    /// Lowest centre height reached in the pocket, m.
    lowest: f64,
    /// Floor contacts: sum of heights and count.
    floor: (f64, f64),
    /// The last wall contact's height and whether the object was rising.
    last_wall: Option<(f64, bool)>,
    /// Where a wall ended under an object rising along it, m: the rim.
    rim: Option<f64>,
}

impl CavityFit {
    /// A fit that begins with the object at `entry` (horizontally) above the
    /// pocket, its yaw to be learned.
    pub fn new(entry: Vec2) -> Self {
        CavityFit {
            entry,
            given_yaw: None,
            facing: Vec2::zeros(),
            walls: [[None; 2]; 2],
            highest: f64::NEG_INFINITY,
            lowest: f64::INFINITY,
            floor: (0.0, 0.0),
            last_wall: None,
            rim: None,
        }
    }

    /// [`Self::new`] for a pocket whose yaw is known (a given map's).
    pub fn with_yaw(entry: Vec2, yaw: f64) -> Self {
        CavityFit {
            given_yaw: Some(yaw),
            ..Self::new(entry)
        }
    }

    /// The pocket's yaw as known so far, in (−45°, 45°], rad (0, the world's
    /// axes, before the object slid along a wall).
    pub fn yaw(&self) -> f64 {
        match self.given_yaw {
            Some(yaw) => yaw,
            None if self.facing.norm() > 0.0 => self.facing.y.atan2(self.facing.x) / 4.0,
            None => 0.0,
        }
    }

    /// A world point in the pocket's frame (turned by −yaw), m.
    fn in_pocket_frame(&self, p: &Vec2) -> Vec2 {
        let (s, c) = self.yaw().sin_cos();
        Vec2::new(c * p.x + s * p.y, -s * p.x + c * p.y)
    }

    /// A wall pushing the object at `p` along the horizontal unit direction
    /// `push`.
    pub fn wall(&mut self, p: &Vec3, push: &Vec3) {
        self.wall_rising(p, push, false, None);
    }

    /// [`Self::wall`] with whether the object was rising along the wall and,
    /// when it was sliding along the wall, its horizontal velocity. The
    /// direction it slides in is the wall's, whatever the friction; a push
    /// does not tell a wall of a turned pocket from a corner of a square one.
    pub fn wall_rising(&mut self, p: &Vec3, push: &Vec3, rising: bool, sliding: Option<Vec3>) {
        self.last_wall = Some((p.z, rising));
        if let (None, Some(v)) = (self.given_yaw, sliding) {
            let phi = v.y.atan2(v.x);
            self.facing += Vec2::new((4.0 * phi).cos(), (4.0 * phi).sin());
        }
        let push = self.in_pocket_frame(&push.xy());
        let at = self.in_pocket_frame(&p.xy());
        for axis in 0..2 {
            // A corner pushes along both axes; a wall mostly along one.
            let side = if push[axis] < -0.5 {
                1
            } else if push[axis] > 0.5 {
                0
            } else {
                continue;
            };
            let farther = self.walls[axis][side].is_none_or(|q| {
                let q = self.in_pocket_frame(&q)[axis];
                (side == 1 && at[axis] > q) || (side == 0 && at[axis] < q)
            });
            if farther {
                self.walls[axis][side] = Some(p.xy());
            }
        }
        self.highest = self.highest.max(p.z);
        self.lowest = self.lowest.min(p.z);
    }

    /// The contact ended. If the object was rising along a wall until then,
    /// the wall ended there: that was the rim.
    pub fn released(&mut self) {
        if let Some((z, true)) = self.last_wall.take() {
            self.rim = Some(self.rim.map_or(z, |r| r.max(z)));
        }
    }

    /// The floor holding the object up at `p`.
    pub fn floor(&mut self, p: &Vec3) {
        self.floor.0 += p.z;
        self.floor.1 += 1.0;
        self.lowest = self.lowest.min(p.z);
    }

    /// True once the floor was felt.
    pub fn floor_felt(&self) -> bool {
        self.floor.1 > 0.0
    }

    /// True once a wall was felt.
    pub fn walled(&self) -> bool {
        self.walls.iter().flatten().any(Option::is_some)
    }

    /// Wall contacts are what makes a cavity: `None` before the first.
    pub fn cavity(&self) -> Option<Cavity> {
        if !self.walled() {
            return None;
        }
        // Everything across the pocket is in its own frame.
        let entry = self.in_pocket_frame(&self.entry);
        let walls = self
            .walls
            .map(|pair| pair.map(|w| w.map(|w| self.in_pocket_frame(&w))));
        let wall = |axis: usize, side: usize| walls[axis][side].map(|w| w[axis]);
        // A wall felt on one side only: the pocket's free travel is taken
        // as mirrored about where the object went in; where it went in
        // against the wall it then felt, which tells nothing, as the
        // largest travel of either axis (a pocket cut for a cube).
        let mirrored = |axis: usize| match (wall(axis, 0), wall(axis, 1)) {
            (None, Some(hi)) => Some((hi - entry[axis]).max(0.0)),
            (Some(lo), None) => Some((entry[axis] - lo).max(0.0)),
            _ => None,
        };
        let both = |axis: usize| match (wall(axis, 0), wall(axis, 1)) {
            (Some(lo), Some(hi)) => Some(((hi - lo) / 2.0).max(0.0)),
            _ => None,
        };
        let travel = [0, 1]
            .iter()
            .filter_map(|&a| both(a).or(mirrored(a)))
            .fold(0.0, f64::max);
        let own = |axis: usize| {
            mirrored(axis)
                .filter(|&t| t > ENTERED_AGAINST)
                .unwrap_or(travel)
        };
        let across = |axis: usize| match (wall(axis, 0), wall(axis, 1)) {
            (Some(lo), Some(hi)) => ((lo + hi) / 2.0, ((hi - lo) / 2.0).max(0.0)),
            (None, Some(hi)) => (hi - own(axis), own(axis)),
            (Some(lo), None) => (lo + own(axis), own(axis)),
            (None, None) => (entry[axis], travel),
        };
        let (x, y) = (across(0), across(1));
        let top = self.rim.unwrap_or(self.highest + RIM_ABOVE_WALL_CONTACT);
        let floor = if self.floor.1 > 0.0 {
            self.floor.0 / self.floor.1
        } else {
            self.lowest - FLOOR_BELOW_REACH
        };
        let yaw = self.yaw();
        let (s, c) = yaw.sin_cos();
        Some(Cavity {
            centre: Vec2::new(c * x.0 - s * y.0, s * x.0 + c * y.0),
            clearance: Vec2::new(x.1, y.1),
            top: top.max(floor),
            floor: floor.min(top),
            yaw,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stroke_with_friction_gives_the_true_normal() {
        // A 15° slope; the support force is tilted 13° by friction along the stroke.
        let a = 15f64.to_radians();
        let n = Vec3::new(-a.sin(), 0.0, a.cos());
        let along = Vec3::new(a.cos(), 0.0, a.sin());
        let origin = Vec3::new(0.4, 0.1, 0.2);
        let mut fit = PlaneFit::default();
        for k in 0..400 {
            let s = (k as f64 / 50.0).sin() * 0.05;
            let friction = if k % 100 < 50 { 0.23 } else { -0.23 };
            let push = (n + along * friction).normalize();
            fit.add(&(origin + along * s), &push);
        }
        let plane = fit.plane(0.0).unwrap();
        assert!(
            plane.normal.angle(&n).to_degrees() < 0.1,
            "{}",
            plane.normal
        );
        assert!(plane.local_position(&origin).z.abs() < 1e-9);
        // The tangent is world x laid into the slope: along the stroke.
        let e = plane.half_extents;
        assert!((e.x - 0.05).abs() < 1e-3 && e.y < 1e-9, "{e:?}");
    }

    #[test]
    fn a_press_in_one_place_takes_the_force_direction() {
        let mut fit = PlaneFit::default();
        for _ in 0..10 {
            fit.add(&Vec3::new(0.3, 0.0, 0.1), &Vec3::z());
        }
        let plane = fit.plane(0.02).unwrap();
        assert_eq!(plane.normal, Vec3::z());
        assert!((plane.half_extents.x - 0.02).abs() < 1e-12);
    }

    #[test]
    fn a_cavity_felt_in_one_corner_is_mirrored_about_its_entry() {
        // Went in against the +x wall: its travel is taken from y's.
        let mut against = CavityFit::new(Vec2::new(0.551, 0.2));
        against.wall(&Vec3::new(0.551, 0.2, 0.12), &-Vec3::x());
        against.wall(&Vec3::new(0.551, 0.201, 0.12), &-Vec3::y());
        let c = against.cavity().unwrap();
        assert!((c.centre - Vec2::new(0.55, 0.2)).norm() < 1e-12, "{c:?}");
        let mut fit = CavityFit::new(Vec2::new(0.55, 0.2));
        fit.wall(&Vec3::new(0.551, 0.2, 0.12), &-Vec3::x());
        fit.wall(
            &Vec3::new(0.551, 0.201, 0.125),
            &Vec3::new(-1.0, -1.0, 0.0).normalize(),
        );
        let c = fit.cavity().unwrap();
        assert!((c.centre - Vec2::new(0.55, 0.2)).norm() < 1e-12);
        assert!((c.clearance - Vec2::new(0.001, 0.001)).norm() < 1e-12);
        assert!((c.top - 0.135).abs() < 1e-12);
        assert!((c.floor - 0.115).abs() < 1e-12);
        // Dragged up along a wall until it ended: that height is the rim.
        let mut dragged = fit;
        dragged.wall_rising(&Vec3::new(0.551, 0.2, 0.14), &-Vec3::x(), true, None);
        dragged.released();
        assert!((dragged.cavity().unwrap().top - 0.14).abs() < 1e-12);
        fit.floor(&Vec3::new(0.551, 0.201, 0.11));
        assert!((fit.cavity().unwrap().floor - 0.11).abs() < 1e-12);
    }

    #[test]
    fn a_turned_pocket_is_learned_turned_from_a_slide_along_its_wall() {
        // A pocket turned 23° about (0.62, 0.16), 3 mm of play along its x
        // and 2 mm along its y; the object lowered in at its centre.
        let yaw = 23f64.to_radians();
        let truth = Cavity {
            centre: Vec2::new(0.62, 0.16),
            clearance: Vec2::new(0.003, 0.002),
            top: 0.14,
            floor: 0.11,
            yaw,
        };
        let at = |x: f64, y: f64| {
            let w = truth.to_world(&Vec3::new(x, y, 0.0));
            Vec3::new(truth.centre.x + w.x, truth.centre.y + w.y, 0.12)
        };
        let pocket = |x: f64, y: f64| truth.to_world(&Vec3::new(x, y, 0.0));
        let mut fit = CavityFit::new(truth.centre);
        // Pushed into a corner first: the world's axes still.
        fit.wall(&at(0.003, 0.002), &pocket(-1.0, -1.0).normalize());
        assert_eq!(fit.yaw(), 0.0);
        // Slid along its +x wall (friction tilting the push), then its +y.
        let tilted = pocket(-1.0, -0.3).normalize();
        fit.wall_rising(&at(0.003, 0.0), &tilted, false, Some(pocket(0.0, 0.01)));
        fit.wall_rising(
            &at(0.0, 0.002),
            &pocket(0.0, -1.0),
            false,
            Some(pocket(-0.01, 0.0)),
        );
        let c = fit.cavity().unwrap();
        assert!((c.yaw - yaw).abs() < 1e-9, "{}", c.yaw.to_degrees());
        assert!((c.centre - truth.centre).norm() < 1e-9, "{c:?}");
        assert!((c.clearance - truth.clearance).norm() < 1e-9, "{c:?}");
        // A given pocket's yaw is kept.
        let mut given = CavityFit::with_yaw(truth.centre, 0.0);
        given.wall_rising(
            &at(0.003, 0.0),
            &pocket(-1.0, 0.0),
            false,
            Some(pocket(0.0, 0.01)),
        );
        assert_eq!(given.cavity().unwrap().yaw, 0.0);
    }
}
