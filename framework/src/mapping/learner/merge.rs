//! The end of a contact: a surface that turns out to be one already known
//! (seen again from another place) is merged into it.

use super::correction::{corrected, corrected_cavity};
use super::{Fit, MapLearner, State, PLANE_BAND, SAME_FACING};
use crate::geometry::{Geometry, Plane};

impl MapLearner {
    /// The contact ended: the surface it taught is merged into one it turns
    /// out to be. True when the map changed.
    pub(super) fn end_contact(&mut self) -> bool {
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
