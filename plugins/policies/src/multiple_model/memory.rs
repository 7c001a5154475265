//! Zone memory: where each submodel was felt, learned from touch.
//!
//! Part of a contact zone tells nothing from the wrench alone: an object
//! lowered into a cavity before it meets a wall, resting on the cavity's
//! floor (a press there reads as a table) or lifted out of it moves as in
//! free space. What tells them apart is where the object is, and where the
//! walls were felt. The memory keeps, per submodel, a few axis-aligned boxes
//! around the robot positions (world frame) at which the wrench clearly
//! favoured that submodel while it was selected (the policy decides what
//! counts); the policy then weighs the submodel while the robot is within
//! `radius` of one of its boxes across and above, `depth` below. Nothing is given beforehand: the first visit of a zone is learned
//! from its contact, a revisit is recalled on entry.

use mmt_framework::signals::Vec3;

/// Boxes kept per submodel: separate zones of one kind (two tables) each
/// get their own, so that the free space between them is not remembered.
pub const REGIONS: usize = 8;

/// One remembered zone: the box spanned by the positions felt in it, m.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Region {
    min: Vec3,
    max: Vec3,
}

impl Region {
    /// Distance from `p` to the box (0 inside), by the largest axis gap.
    fn gap(&self, p: &Vec3) -> f64 {
        (0..3)
            .map(|i| (self.min[i] - p[i]).max(p[i] - self.max[i]).max(0.0))
            .fold(0.0, f64::max)
    }

    /// True when `p` is within `radius` of the box across and above it, or
    /// within `depth` below it (world z up).
    fn near(&self, p: &Vec3, radius: f64, depth: f64) -> bool {
        let across = (0..2).all(|i| self.min[i] - p[i] <= radius && p[i] - self.max[i] <= radius);
        across && p.z - self.max.z <= radius && self.min.z - p.z <= depth
    }

    fn grow(&mut self, p: &Vec3) {
        self.min = self.min.inf(p);
        self.max = self.max.sup(p);
    }
}

/// The boxes of each submodel; allocated once, at configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct ZoneMemory {
    regions: Vec<[Option<Region>; REGIONS]>,
    radius: f64,
    depth: f64,
}

impl ZoneMemory {
    /// An empty memory for `n` submodels; a position within `radius`, m, of
    /// a box across and above it, or within `depth`, m, below it, is in its
    /// zone. Below reaches further: a zone felt part-way down (a pocket's
    /// walls) goes deeper, to a floor, while nothing lies below a surface
    /// that the object rested on.
    pub fn new(n: usize, radius: f64, depth: f64) -> Self {
        ZoneMemory {
            regions: vec![[None; REGIONS]; n],
            radius,
            depth: depth.max(radius),
        }
    }

    /// Remembers that submodel `s` was felt at `p`: the box within `radius`
    /// grows to hold it, or a new box starts there (when all are taken, the
    /// nearest grows).
    pub fn felt(&mut self, s: usize, p: &Vec3) {
        let radius = self.radius;
        let Some(regions) = self.regions.get_mut(s) else {
            return;
        };
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return;
        }
        let nearest = regions
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.map(|r| (i, r.gap(p))))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match (nearest, regions.iter().position(Option::is_none)) {
            (Some((i, gap)), _) if gap <= radius => {
                if let Some(r) = regions[i].as_mut() {
                    r.grow(p)
                }
            }
            (_, Some(free)) => regions[free] = Some(Region { min: *p, max: *p }),
            (Some((i, _)), None) => {
                if let Some(r) = regions[i].as_mut() {
                    r.grow(p)
                }
            }
            (None, None) => {}
        }
    }

    /// True when `p` lies near a box where `s` was felt: within `radius`
    /// across and above it, within `depth` below it.
    pub fn recalls(&self, s: usize, p: &Vec3) -> bool {
        self.regions.get(s).is_some_and(|regions| {
            regions
                .iter()
                .flatten()
                .any(|r| r.near(p, self.radius, self.depth))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zone_is_recalled_near_where_it_was_felt_and_nowhere_else() {
        let mut m = ZoneMemory::new(2, 0.01, 0.03);
        assert!(!m.recalls(1, &Vec3::new(0.0, 0.0, 0.0)));
        // A stroke along x on a surface.
        for i in 0..=40 {
            m.felt(1, &Vec3::new(0.005 * i as f64, 0.0, 0.04));
        }
        assert!(m.recalls(1, &Vec3::new(0.1, 0.005, 0.045)));
        assert!(m.recalls(1, &Vec3::new(0.205, 0.0, 0.04)));
        assert!(!m.recalls(1, &Vec3::new(0.1, 0.0, 0.06)), "above it");
        // Below, it reaches `depth`: where a pocket's floor lies under the
        // walls that were felt.
        assert!(m.recalls(1, &Vec3::new(0.1, 0.0, 0.015)));
        assert!(!m.recalls(1, &Vec3::new(0.1, 0.0, 0.005)));
        assert!(!m.recalls(1, &Vec3::new(0.1, 0.02, 0.03)), "beside it");
        assert!(
            !m.recalls(0, &Vec3::new(0.1, 0.0, 0.04)),
            "another submodel"
        );
        // A second zone of the same kind far away gets its own box: the
        // space between them is not remembered.
        m.felt(1, &Vec3::new(0.6, 0.0, 0.04));
        assert!(m.recalls(1, &Vec3::new(0.6, 0.0, 0.04)));
        assert!(!m.recalls(1, &Vec3::new(0.4, 0.0, 0.04)));
    }

    #[test]
    fn when_every_box_is_taken_the_nearest_grows_and_bad_input_is_ignored() {
        let mut m = ZoneMemory::new(1, 0.001, 0.001);
        for i in 0..REGIONS {
            m.felt(0, &Vec3::new(i as f64, 0.0, 0.0));
        }
        m.felt(0, &Vec3::new(7.5, 0.0, 0.0));
        assert!(m.recalls(0, &Vec3::new(7.25, 0.0, 0.0)));
        m.felt(0, &Vec3::new(f64::NAN, 0.0, 0.0));
        m.felt(5, &Vec3::new(0.0, 0.0, 0.0));
        assert!(!m.recalls(0, &Vec3::new(0.5, 0.0, 0.0)));
        assert!(!m.recalls(5, &Vec3::new(0.0, 0.0, 0.0)));
    }
}
