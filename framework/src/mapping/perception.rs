//! A perceived map: the world's objects as a camera (or a CAD model placed
//! by hand) would give them, close but never exact (§8.2 names visual
//! reconstruction, with its uncertainty, as the most important future work).
//!
//! Each object's pose and size are drawn once per run, seeded by the run's
//! seed, from independent Gaussians of the declared standard deviations:
//! its position on every world axis, its orientation (a surface's normal
//! tilted about a random axis in its face; a cavity block turned about its
//! vertical axis, the only way the 1DOF cavity may turn), and each extent.
//! The draw moves the map's entry only, never the simulated world.

use crate::signals::Vec3;
use crate::world::{Shape, World};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// `system.map.perception`: the standard deviations of a perceived map's
/// error per object. Each is 0 by default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Perception {
    /// Position σ on each world axis, m.
    pub position: f64,
    /// Orientation σ, rad: a surface's tilt, a cavity block's turn about z.
    pub angle: f64,
    /// σ of each extent (a surface's sides, a block's size and its pocket's), m.
    pub size: f64,
}

/// Largest σ of each kind `mmt check` accepts: beyond them the draw is no
/// longer a map of this world (a 0.1 m σ moves a table off its stand).
pub const MAX_POSITION: f64 = 0.1;
/// See [`MAX_POSITION`], rad (20°).
pub const MAX_ANGLE: f64 = 0.35;
/// See [`MAX_POSITION`], m.
pub const MAX_SIZE: f64 = 0.05;

/// Smallest extent a drawn size keeps, m: a pocket a draw would close
/// stays open by its width.
const MIN_EXTENT: f64 = 1e-3;

/// Decorrelates the map's draw from the sensor noise of the same seed.
const STREAM: u64 = 0x6d61_705f_7065_7263;

impl Perception {
    /// What is wrong with the σs, if anything: the field and the message.
    pub fn problem(&self) -> Option<(&'static str, String)> {
        for (field, v, max, unit) in [
            ("position", self.position, MAX_POSITION, "m"),
            ("angle", self.angle, MAX_ANGLE, "rad"),
            ("size", self.size, MAX_SIZE, "m"),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Some((
                    field,
                    format!("the perceived map's {field} σ {v} {unit} is out of range: allowed [0, {max}] {unit}"),
                ));
            }
        }
        None
    }

    /// `world` as this perception sees it in the run of `seed`.
    pub fn perceived(&self, world: &World, seed: u64) -> World {
        let mut rng = StdRng::seed_from_u64(seed ^ STREAM);
        let mut out = world.clone();
        for o in &mut out.objects {
            o.shape = self.draw(&o.shape, &mut rng);
        }
        out
    }

    fn draw(&self, shape: &Shape, rng: &mut StdRng) -> Shape {
        let gauss =
            |rng: &mut StdRng, sigma: f64| Normal::new(0.0, sigma).map_or(0.0, |n| n.sample(rng));
        let shift = [0, 1, 2].map(|_| gauss(rng, self.position));
        match *shape {
            Shape::Surface {
                top_centre,
                size,
                thickness,
                normal,
                yaw,
            } => {
                let n = Vec3::from(normal).normalize();
                // A tilt about a random axis in the face.
                let across =
                    crate::geometry::face_tangent(&n, rng.random_range(0.0..std::f64::consts::TAU));
                let tilt = gauss(rng, self.angle);
                let tilted = (n * tilt.cos() + n.cross(&across) * tilt.sin()).normalize();
                let grown = [0, 1].map(|i| (size[i] + gauss(rng, self.size)).max(MIN_EXTENT));
                Shape::Surface {
                    top_centre: [0, 1, 2].map(|i| top_centre[i] + shift[i]),
                    size: grown,
                    thickness,
                    normal: [tilted.x, tilted.y, tilted.z],
                    yaw: keeping_edges(&n, yaw, &tilted),
                }
            }
            Shape::CavityBlock {
                base_centre,
                size,
                pocket,
                yaw,
            } => {
                let turn = gauss(rng, self.angle);
                let mut grown =
                    [0, 1, 2].map(|i| (size[i] + gauss(rng, self.size)).max(MIN_EXTENT));
                let opening = [0, 1, 2]
                    .map(|i| (pocket[i] + gauss(rng, self.size)).clamp(MIN_EXTENT, f64::MAX));
                // The pocket stays inside its block.
                for i in 0..3 {
                    grown[i] = grown[i].max(opening[i] + MIN_EXTENT);
                }
                Shape::CavityBlock {
                    base_centre: [0, 1, 2].map(|i| base_centre[i] + shift[i]),
                    size: grown,
                    pocket: opening,
                    yaw: yaw + turn,
                }
            }
        }
    }
}

/// The yaw about `tilted` whose edges are those of the face of normal `n`
/// turned by `yaw`, tilted with it: a face's yaw is measured from its level
/// edge `ẑ × n`, which a tilt of a level face turns to wherever the tilt
/// leans, and a table tilted by 5° must not also be turned by 130°.
fn keeping_edges(n: &Vec3, yaw: f64, tilted: &Vec3) -> f64 {
    let edge = crate::geometry::face_tangent(n, yaw);
    let along = edge - tilted * tilted.dot(&edge);
    if along.norm() < 1e-9 {
        return yaw;
    }
    let level = crate::geometry::face_tangent(tilted, 0.0);
    tilted.dot(&level.cross(&along)).atan2(level.dot(&along))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Geometry;

    fn lab() -> World {
        crate::world::thesis_lab()
    }

    #[test]
    fn a_perceived_map_is_drawn_once_per_seed_with_the_declared_spread() {
        let world = lab();
        let p = Perception {
            position: 0.01,
            angle: 5f64.to_radians(),
            size: 0.0,
        };
        assert_eq!(p.perceived(&world, 7), p.perceived(&world, 7));
        assert_ne!(p.perceived(&world, 7), p.perceived(&world, 8));
        // Over many seeds the table's height and tilt spread as declared.
        let (mut dz, mut tilt) = (Vec::new(), Vec::new());
        for seed in 0..400 {
            let seen = p.perceived(&world, seed);
            let (
                Shape::Surface { top_centre: a, .. },
                Shape::Surface {
                    top_centre: b,
                    normal,
                    ..
                },
            ) = (&world.objects[0].shape, &seen.objects[0].shape)
            else {
                panic!("the lab's first object is its table");
            };
            dz.push(b[2] - a[2]);
            tilt.push(Vec3::from(*normal).angle(&Vec3::z()));
        }
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        assert!((rms(&dz) - 0.01).abs() < 0.0015, "height σ {}", rms(&dz));
        let t = rms(&tilt).to_degrees();
        assert!((t - 5.0).abs() < 0.75, "tilt σ {t}°");
        // A tilt keeps the table's edges: its tangent stays along world x
        // within the tilt.
        for seed in 0..50 {
            let seen = p.perceived(&world, seed);
            let Geometry::Plane(plane) = seen.objects[0].shape.geometry(&seen.grasped) else {
                panic!("a table");
            };
            let off = plane.tangent.angle(&Vec3::x()).to_degrees();
            assert!(off < 25.0, "seed {seed}: the table turned {off}°");
        }
        // No spread, no error: the world's own map.
        let exact = Perception::default().perceived(&world, 3);
        assert_eq!(exact, world);
    }

    #[test]
    fn a_drawn_pocket_stays_open_and_inside_its_block() {
        let world = lab();
        let p = Perception {
            position: 0.0,
            angle: 0.0,
            size: MAX_SIZE,
        };
        for seed in 0..200 {
            let seen = p.perceived(&world, seed);
            for o in &seen.objects {
                if let Shape::CavityBlock { size, pocket, .. } = o.shape {
                    assert!((0..3).all(|i| pocket[i] >= MIN_EXTENT && size[i] > pocket[i]));
                    assert!(matches!(
                        o.shape.geometry(&seen.grasped),
                        Geometry::Cavity(_)
                    ));
                }
            }
        }
    }

    #[test]
    fn a_spread_beyond_the_declared_limits_is_named() {
        let p = Perception {
            angle: 1.0,
            ..Perception::default()
        };
        assert_eq!(p.problem().map(|(f, _)| f), Some("angle"));
        let p = Perception {
            position: f64::NAN,
            ..Perception::default()
        };
        assert_eq!(p.problem().map(|(f, _)| f), Some("position"));
        assert_eq!(Perception::default().problem(), None);
    }
}
