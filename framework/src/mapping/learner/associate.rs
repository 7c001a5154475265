//! Which object a contact teaches (one it matches, or a new one), and what
//! each sample of the contact teaches it.

use super::correction::{corrected, corrected_cavity};
use super::{
    Entry, Fit, MapLearner, State, ALONG_WALL, COLUMN_SLACK, FACING, PLANE_BAND, SIDEWAYS, SLIDING,
    STILL,
};
use crate::geometry::Geometry;
use crate::map::{MapObject, ObjectId};
use crate::mapping::fit::{CavityFit, PlaneFit};
use crate::signals::Vec3;

impl MapLearner {
    /// The entry a contact at `p` pushing along `push` teaches: one it
    /// matches, or a new one (`None` when the map is full).
    pub(super) fn associate(&mut self, p: &Vec3, push: &Vec3, sideways: bool) -> Option<usize> {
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
    pub(super) fn teach(&mut self, i: usize, p: &Vec3, v: &Vec3, push: &Vec3) -> bool {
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
    pub(super) fn absorb_floor(&mut self, cavity: usize, c: &crate::geometry::Cavity) {
        for (j, e) in self.entries.iter_mut().enumerate() {
            if let (false, None, Geometry::Plane(plane)) = (j == cavity, e.given, e.object.geometry)
            {
                if c.in_column(&plane.origin, COLUMN_SLACK) && plane.origin.z < c.top {
                    e.state = State::Removed;
                }
            }
        }
    }
}
