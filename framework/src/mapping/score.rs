//! A learned map against the world it was learned in, and as a `world`
//! fragment a user can reuse.

use crate::geometry::{support_distance, Cavity, Geometry, Plane};
use crate::plugin::{MapObject, ObjectId};
use crate::signals::Vec3;
use crate::world::World;
use serde::Serialize;
use std::fmt::Write as _;

/// One learned object scored against the world object it stands for.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectScore {
    /// The map's object id.
    pub object: ObjectId,
    /// `surface` or `cavity`.
    pub kind: &'static str,
    /// The world object it stands for (the nearest of its kind), if any.
    pub truth: Option<String>,
    /// A surface: how far its plane lies from the true one along the true
    /// normal. A cavity: how far its axis lies from the true one. m.
    pub position_error: f64,
    /// A surface: the angle between its normal and the true one. A cavity:
    /// the angle between its walls and the true ones (yaw, modulo 90°).
    /// Degrees.
    pub orientation_error: Option<f64>,
    /// A cavity: the largest error of its four walls (the centre's travel
    /// to each, pocket frame), m.
    pub wall_error: Option<f64>,
}

/// Each object of `learned` against the nearest world object of its kind.
pub fn score(learned: &[MapObject], world: &World) -> Vec<ObjectScore> {
    let truths: Vec<(&str, Geometry)> = world
        .objects
        .iter()
        .map(|o| (o.id.as_str(), o.shape.geometry(&world.grasped)))
        .collect();
    learned
        .iter()
        .filter_map(|m| match m.geometry {
            Geometry::Plane(plane) => {
                let best = truths
                    .iter()
                    .filter_map(|(id, g)| match g {
                        Geometry::Plane(t) => Some((*id, plane_errors(&plane, t))),
                        _ => None,
                    })
                    .min_by(|a, b| {
                        let cost = |e: (f64, f64)| e.0 + e.1.to_radians() * 0.1;
                        cost(a.1).total_cmp(&cost(b.1))
                    });
                Some(ObjectScore {
                    object: m.object,
                    kind: "surface",
                    truth: best.map(|(id, _)| id.to_string()),
                    position_error: best.map_or(f64::NAN, |(_, e)| e.0),
                    orientation_error: best.map(|(_, e)| e.1),
                    wall_error: None,
                })
            }
            Geometry::Cavity(cavity) => {
                let best = truths
                    .iter()
                    .filter_map(|(id, g)| match g {
                        Geometry::Cavity(t) => Some((*id, t)),
                        _ => None,
                    })
                    .min_by(|a, b| {
                        let d = |t: &Cavity| (t.centre - cavity.centre).norm();
                        d(a.1).total_cmp(&d(b.1))
                    });
                Some(ObjectScore {
                    object: m.object,
                    kind: "cavity",
                    truth: best.map(|(id, _)| id.to_string()),
                    position_error: best
                        .map_or(f64::NAN, |(_, t)| (t.centre - cavity.centre).norm()),
                    orientation_error: best.map(|(_, t)| yaw_error(&cavity, t)),
                    wall_error: best.map(|(_, t)| wall_error(&cavity, t)),
                })
            }
            Geometry::Free => None,
        })
        .collect()
}

/// (offset along the true normal, m; angle between the normals, degrees).
fn plane_errors(learned: &Plane, truth: &Plane) -> (f64, f64) {
    let offset = truth.local_position(&learned.origin).z.abs();
    let angle = learned.normal.angle(&truth.normal).to_degrees();
    (offset, angle)
}

/// The angle between two pockets' walls, degrees: their yaws apart,
/// modulo the quarter turn that maps a rectangle's walls onto each other's.
fn yaw_error(learned: &Cavity, truth: &Cavity) -> f64 {
    let quarter = std::f64::consts::FRAC_PI_2;
    let d = (learned.yaw - truth.yaw).rem_euclid(quarter);
    d.min(quarter - d).to_degrees()
}

/// The largest error of a cavity's four walls, each the centre's
/// coordinate at contact in the true pocket's frame, m.
fn wall_error(learned: &Cavity, truth: &Cavity) -> f64 {
    let walls = |c: &Cavity| {
        let centre = truth.to_pocket(&Vec3::new(c.centre.x, c.centre.y, 0.0));
        [
            centre.x - c.clearance.x,
            centre.x + c.clearance.x,
            centre.y - c.clearance.y,
            centre.y + c.clearance.y,
        ]
    };
    walls(learned)
        .iter()
        .zip(walls(truth))
        .map(|(l, t)| (l - t).abs())
        .fold(0.0, f64::max)
}

/// The learned map a run's records end with: every map update its reports
/// carried ([`crate::plugin::ReportMsg::map`]), applied in order, as the
/// local site applied them.
pub fn learned_from(records: &[crate::record::TickRecord]) -> Vec<MapObject> {
    after_touch(&[], records)
}

/// The map a run that began with `prior` ends with: the prior, with every
/// map update its reports carried applied in order.
pub fn after_touch(prior: &[MapObject], records: &[crate::record::TickRecord]) -> Vec<MapObject> {
    let mut map = prior.to_vec();
    for update in records.iter().filter_map(|r| r.remote.map.as_ref()) {
        super::apply_update(&mut map, update, usize::MAX);
    }
    map.sort_by_key(|m| m.object);
    map
}

/// A world object the map given held farther off than touch corrects, and
/// that touch found elsewhere: two map objects now stand for it, and the
/// run renders the one touch found where the robot meets it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapFault {
    /// The world object.
    pub truth: String,
    /// The given map's object, and how far off it still is, m.
    pub given: ObjectId,
    /// Its error, m (a surface's along the true normal, a cavity's axis).
    pub given_error: f64,
    /// The object touch found, and its error, m.
    pub found: ObjectId,
    /// Its error, m.
    pub found_error: f64,
    /// How far from a given object touch corrects it
    /// (`system.map.learn.correction`), m: what the system declares possible.
    pub bound: f64,
}

/// The faults of a map that began with `given` objects (ids below
/// `given`) and ended as `after` scores it: a world object that a given
/// object still misses by more than `bound` while an object touch learned
/// stands for it within `bound`.
pub fn faults(after: &[ObjectScore], given: usize, bound: f64) -> Vec<MapFault> {
    let found = |g: &ObjectScore| {
        after.iter().find(|n| {
            (n.object as usize) >= given
                && n.kind == g.kind
                && n.truth == g.truth
                && n.position_error <= bound
        })
    };
    after
        .iter()
        .filter(|g| (g.object as usize) < given && g.position_error > bound)
        .filter_map(|g| {
            let n = found(g)?;
            Some(MapFault {
                truth: g.truth.clone()?,
                given: g.object,
                given_error: g.position_error,
                found: n.object,
                found_error: n.position_error,
                bound,
            })
        })
        .collect()
}

/// A learned map in a run's report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapReport {
    /// The map the run began with (given, perceived or wrong) against the
    /// truth; empty when it began empty.
    pub given: Vec<ObjectScore>,
    /// The map the run ended with against the truth: the given objects as
    /// touch left them, and those it learned.
    pub after: Vec<ObjectScore>,
    /// World objects touch found away from where the given map held them.
    pub faults: Vec<MapFault>,
    /// Each learned (or corrected) object against the truth.
    pub objects: Vec<ObjectScore>,
    /// The map as a `world` fragment (written to `learned-map.ron`).
    #[serde(skip)]
    pub fragment: String,
    /// The map learned, for the figure.
    #[serde(skip)]
    pub learned: Vec<MapObject>,
    /// The world's objects as a given map holds them, for the figure.
    #[serde(skip)]
    pub truth: Vec<MapObject>,
}

/// What touch does not see of an object, filled in for the fragment: a
/// surface's thickness, a cavity block's walls and the block under its
/// floor, m.
const UNSEEN_THICKNESS: f64 = 0.02;

/// The learned objects as a `world` section (RON) a user can paste into an
/// environment file: each surface's face and each cavity's block, for a
/// grasped cube of edge `size` m. Ids are `learned_<id>`; the submodel of
/// each is named by `submodel_id`. Friction is the world's default: touch
/// identifies it into the map's parameters, not into its geometry.
pub fn world_fragment(
    learned: &[MapObject],
    size: f64,
    submodel_id: impl Fn(u16) -> String,
) -> String {
    let half = size / 2.0;
    let mut out = String::from(
        "// The map learned from touch, as world objects (mmt run's learned-map.ron).\n// What touch does not see is filled in: surfaces 20 mm thick, pocket walls\n// and the block under the floor 20 mm.\nworld: (\n    objects: [\n",
    );
    for m in learned {
        let id = format!("learned_{}", m.object);
        let submodel = submodel_id(m.submodel);
        let shape = match m.geometry {
            Geometry::Plane(p) => {
                let face = p.origin - p.normal * support_distance(&p.normal, half);
                // The yaw is taken from the normal as written (to 4
                // decimals), as the loader will take it.
                let written = p.normal.map(|v| (v * 1e4).round() / 1e4).normalize();
                let level = crate::geometry::face_tangent(&written, 0.0);
                let yaw = p
                    .normal
                    .dot(&level.cross(&p.tangent))
                    .atan2(level.dot(&p.tangent));
                format!(
                    "Surface(top_centre: ({:.4}, {:.4}, {:.4}), size: ({:.4}, {:.4}), thickness: {UNSEEN_THICKNESS}, normal: ({:.4}, {:.4}, {:.4}), yaw: {:.4})",
                    face.x, face.y, face.z,
                    2.0 * p.half_extents.x, 2.0 * p.half_extents.y,
                    p.normal.x, p.normal.y, p.normal.z, yaw
                )
            }
            Geometry::Cavity(c) => {
                let pocket = (2.0 * (c.clearance.x + half), 2.0 * (c.clearance.y + half));
                let depth = (c.top - c.floor).max(1e-3);
                let block_top = c.top - half;
                let height = depth + UNSEEN_THICKNESS;
                format!(
                    "CavityBlock(base_centre: ({:.4}, {:.4}, {:.4}), size: ({:.4}, {:.4}, {:.4}), pocket: ({:.4}, {:.4}, {:.4}), yaw: {:.4})",
                    c.centre.x, c.centre.y, block_top - height,
                    pocket.0 + 2.0 * UNSEEN_THICKNESS, pocket.1 + 2.0 * UNSEEN_THICKNESS, height,
                    pocket.0, pocket.1, depth, c.yaw
                )
            }
            Geometry::Free => continue,
        };
        let _ = writeln!(
            out,
            "        (id: \"{id}\", submodel: \"{submodel}\", shape: {shape}),"
        );
    }
    out.push_str("    ],\n)\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::Vec2;
    use crate::world::{Grasped, Shape};

    fn world() -> World {
        crate::world::thesis_lab()
    }

    #[test]
    fn a_learned_table_a_millimetre_high_and_a_degree_off_scores_so() {
        let tilt = 1f64.to_radians();
        let normal = Vec3::new(tilt.sin(), 0.0, tilt.cos());
        let learned = [
            MapObject {
                object: 0,
                submodel: 1,
                geometry: Geometry::Plane(Plane::oriented(
                    Vec3::new(0.3, 0.0, 0.041),
                    normal,
                    0.0,
                    Vec2::new(0.1, 0.1),
                )),
            },
            MapObject {
                object: 1,
                submodel: 2,
                geometry: Geometry::Cavity(Cavity {
                    centre: Vec2::new(0.5505, 0.2),
                    clearance: Vec2::new(0.001, 0.0015),
                    top: 0.13,
                    floor: 0.11,
                    yaw: 0.0,
                }),
            },
        ];
        let s = score(&learned, &world());
        assert_eq!(s[0].truth.as_deref(), Some("table"));
        assert!((s[0].position_error - 0.001).abs() < 1e-9);
        assert!((s[0].orientation_error.unwrap() - 1.0).abs() < 1e-9);
        assert_eq!(s[1].truth.as_deref(), Some("block"));
        assert!(
            (s[1].wall_error.unwrap() - 0.0005).abs() < 1e-9,
            "{:?}",
            s[1]
        );
    }

    #[test]
    fn the_fragment_loads_back_as_the_shapes_it_was_learned_as() {
        let cavity = Cavity {
            centre: Vec2::new(0.55, 0.2),
            clearance: Vec2::new(0.001, 0.002),
            top: 0.14,
            floor: 0.11,
            yaw: 0.0,
        };
        // A face a hundredth of a degree off level, turned, and a slope.
        let tilt = 0.01f64.to_radians();
        let level = Plane::oriented(
            Vec3::new(0.3, -0.15, 0.1),
            Vec3::new(tilt.sin(), 0.0, tilt.cos()),
            0.4,
            Vec2::new(0.07, 0.06),
        );
        let a = 20f64.to_radians();
        let slope = Plane::oriented(
            Vec3::new(0.5, 0.1, 0.2),
            Vec3::new(0.0, -a.sin(), a.cos()),
            0.0,
            Vec2::new(0.1, 0.05),
        );
        let learned = [
            MapObject {
                object: 3,
                submodel: 2,
                geometry: Geometry::Cavity(cavity),
            },
            MapObject {
                object: 4,
                submodel: 1,
                geometry: Geometry::Plane(level),
            },
            MapObject {
                object: 5,
                submodel: 1,
                geometry: Geometry::Plane(slope),
            },
        ];
        let text = world_fragment(&learned, 0.08, |s| {
            ["free", "table", "cavity"][s as usize].into()
        });
        let shapes: Vec<Shape> = text
            .lines()
            .filter_map(|l| {
                l.split_once("shape: ")
                    .map(|(_, s)| s.trim_end_matches("),"))
            })
            .map(|s| ron::from_str(s).unwrap_or_else(|e| panic!("{s}: {e}")))
            .collect();
        assert!(
            text.contains("id: \"learned_3\", submodel: \"cavity\""),
            "{text}"
        );
        let grasped = Grasped::default();
        for (shape, m) in shapes.iter().zip(&learned) {
            match (shape.geometry(&grasped), m.geometry) {
                (Geometry::Cavity(c), Geometry::Cavity(l)) => {
                    assert!((c.centre - l.centre).norm() < 1e-4, "{c:?}");
                    assert!((c.clearance - l.clearance).norm() < 1e-4, "{c:?}");
                    assert!((c.top - l.top).abs() < 1e-4 && (c.floor - l.floor).abs() < 1e-4);
                }
                (Geometry::Plane(p), Geometry::Plane(l)) => {
                    assert!(p.normal.angle(&l.normal) < 1e-3, "{p:?} against {l:?}");
                    assert!((p.origin - l.origin).norm() < 2e-4, "{p:?} against {l:?}");
                    assert!(p.tangent.angle(&l.tangent) < 1e-3, "{p:?} against {l:?}");
                    assert!((p.half_extents - l.half_extents).norm() < 1e-4);
                }
                other => panic!("{other:?}"),
            }
        }
    }
}
