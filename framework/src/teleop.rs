//! The teleoperation map with a clutch (§6.1): master handle position to the
//! slave's target. While the clutch button is held no position is sent, so
//! the operator can re-centre the handle; on release the map re-anchors so
//! that the slave continues from where it stopped.

use crate::plugin::MasterState;
use crate::signals::Vec3;

/// Master → slave position map with clutch and scaling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeleopMap {
    scaling: f64,
    anchor_master: Vec3,
    anchor_slave: Vec3,
    target: Vec3,
    clutched: bool,
}

impl TeleopMap {
    /// A map with `scaling` (slave metres per master metre) that sends
    /// `slave_start` while the handle is at `master_start`.
    pub fn new(scaling: f64, master_start: Vec3, slave_start: Vec3) -> Self {
        TeleopMap {
            scaling,
            anchor_master: master_start,
            anchor_slave: slave_start,
            target: slave_start,
            clutched: false,
        }
    }

    /// Scaling, slave metres per master metre.
    pub fn scaling(&self) -> f64 {
        self.scaling
    }

    /// The slave target for this master state, or `None` while the clutch
    /// is held (the slave keeps its last target).
    pub fn update(&mut self, master: &MasterState) -> Option<Vec3> {
        if master.clutch {
            self.clutched = true;
            return None;
        }
        if self.clutched {
            self.clutched = false;
            self.anchor_master = master.position;
            self.anchor_slave = self.target;
        }
        self.target = self.anchor_slave + (master.position - self.anchor_master) * self.scaling;
        Some(self.target)
    }

    /// The last target sent, m.
    pub fn target(&self) -> Vec3 {
        self.target
    }

    /// Master position that will map to slave position `slave` once the
    /// handle, now at `handle`, is engaged: with the current anchors, or while
    /// the clutch is held with the anchors its release at `handle` will set.
    pub fn master_for(&self, slave: &Vec3, handle: &Vec3) -> Vec3 {
        if self.clutched {
            handle + (slave - self.target) / self.scaling
        } else {
            self.anchor_master + (slave - self.anchor_slave) / self.scaling
        }
    }

    /// True while the clutch is held.
    pub fn clutched(&self) -> bool {
        self.clutched
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64, clutch: bool) -> MasterState {
        MasterState {
            position: Vec3::new(x, 0.0, 0.0),
            clutch,
            ..Default::default()
        }
    }

    #[test]
    fn the_clutch_lets_the_handle_recentre_without_moving_the_slave() {
        let mut map = TeleopMap::new(2.0, Vec3::zeros(), Vec3::new(0.5, 0.0, 0.1));
        assert_eq!(map.update(&at(0.05, false)), Some(Vec3::new(0.6, 0.0, 0.1)));
        assert_eq!(map.update(&at(0.05, true)), None);
        assert_eq!(map.update(&at(-0.05, true)), None);
        assert_eq!(map.target(), Vec3::new(0.6, 0.0, 0.1));
        // Released at −0.05: the slave continues from 0.6.
        assert_eq!(
            map.update(&at(-0.05, false)),
            Some(Vec3::new(0.6, 0.0, 0.1))
        );
        assert_eq!(map.update(&at(0.0, false)), Some(Vec3::new(0.7, 0.0, 0.1)));
        let engaged = map.master_for(&Vec3::new(0.8, 0.0, 0.1), &Vec3::zeros());
        assert!((engaged - Vec3::new(0.05, 0.0, 0.0)).norm() < 1e-12);
        // While clutched, the anchors are those the release will set.
        map.update(&at(0.0, true));
        let h = Vec3::new(-0.02, 0.0, 0.0);
        let clutched = map.master_for(&Vec3::new(0.75, 0.0, 0.1), &h);
        assert!((clutched - Vec3::new(0.005, 0.0, 0.0)).norm() < 1e-12);
    }
}
