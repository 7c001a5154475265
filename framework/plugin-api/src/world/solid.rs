//! Oriented boxes: the volume a fixed object fills, for the loader's checks
//! (objects that share volume, a start inside an object) and the simulated
//! rig's colliders.

use crate::signals::Vec3;

/// A box of any orientation, world frame, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solid {
    /// Centre.
    pub centre: Vec3,
    /// Unit axes of the box (orthonormal, right-handed).
    pub axes: [Vec3; 3],
    /// Half extents along `axes`.
    pub half: Vec3,
}

impl Solid {
    /// A box aligned with the world axes.
    pub fn aligned(centre: Vec3, half: Vec3) -> Self {
        Solid {
            centre,
            axes: [Vec3::x(), Vec3::y(), Vec3::z()],
            half,
        }
    }

    /// Half the box's extent along unit direction `d`.
    fn radius_along(&self, d: &Vec3) -> f64 {
        (0..3)
            .map(|i| self.half[i] * self.axes[i].dot(d).abs())
            .sum()
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for k in 0..3 {
            let mut e = Vec3::zeros();
            e[k] = 1.0;
            let r = self.radius_along(&e);
            lo[k] = self.centre[k] - r;
            hi[k] = self.centre[k] + r;
        }
        (lo, hi)
    }

    /// How deep two boxes interpenetrate, m: the smallest overlap of their
    /// projections over the separating axes of the separating-axis theorem
    /// (each box's 3 face normals and the 9 edge cross products). Zero or
    /// negative when they are apart or only touch.
    pub fn penetration(&self, other: &Solid) -> f64 {
        let gap = other.centre - self.centre;
        let mut depth = f64::INFINITY;
        let mut test = |d: Vec3| {
            let n = d.norm();
            if n < 1e-9 {
                // Parallel edges give no axis of their own.
                return;
            }
            let d = d / n;
            let overlap = self.radius_along(&d) + other.radius_along(&d) - gap.dot(&d).abs();
            depth = depth.min(overlap);
        };
        for a in self.axes.iter().chain(other.axes.iter()) {
            test(*a);
        }
        for a in &self.axes {
            for b in &other.axes {
                test(a.cross(b));
            }
        }
        depth
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turned(centre: Vec3, half: Vec3, yaw: f64) -> Solid {
        let (s, c) = yaw.sin_cos();
        Solid {
            centre,
            axes: [Vec3::new(c, s, 0.0), Vec3::new(-s, c, 0.0), Vec3::z()],
            half,
        }
    }

    #[test]
    fn aligned_boxes_overlap_by_their_shared_depth() {
        let a = Solid::aligned(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1));
        let b = Solid::aligned(Vec3::new(0.15, 0.0, 0.0), Vec3::new(0.1, 0.1, 0.1));
        assert!((a.penetration(&b) - 0.05).abs() < 1e-12);
        let touching = Solid::aligned(Vec3::new(0.2, 0.0, 0.0), Vec3::new(0.1, 0.1, 0.1));
        assert!(a.penetration(&touching).abs() < 1e-12);
    }

    #[test]
    fn a_turned_box_reaches_with_its_corner() {
        // A 0.1 m square beside a 0.2 m one is apart; turned 45° and moved
        // closer, its corner reaches into the larger one.
        let a = Solid::aligned(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1));
        let b = turned(Vec3::new(0.22, 0.0, 0.0), Vec3::new(0.05, 0.05, 0.1), 0.0);
        assert!(a.penetration(&b) < 0.0);
        let c = turned(
            Vec3::new(0.16, 0.0, 0.0),
            Vec3::new(0.05, 0.05, 0.1),
            std::f64::consts::FRAC_PI_4,
        );
        // Its corner reaches to 0.16 − 0.0707 = 0.089 < 0.1: inside.
        assert!(a.penetration(&c) > 0.01);
        let (lo, hi) = c.bounds();
        assert!((hi[0] - lo[0] - 0.1 * 2f64.sqrt()).abs() < 1e-12);
    }
}
