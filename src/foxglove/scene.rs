//! What Foxglove's 3D panel shows of a run: the world's objects as the
//! boxes they are built of (labelled with their ids), the grasped object,
//! the local model's virtual position and the measured and rendered forces
//! as arrows on the object. Frames: `world` (the robot base), `object` (the
//! grasped object's centre; its orientation is held fixed, §6.1) and
//! `proxy` (the virtual position), all with the world's axes.
//!
//! The moving parts are sent at [`MOVING_HZ`] of run time, the world's
//! objects once a second (so a panel opened or seeked mid-run draws them).

use super::schemas::*;
use mmt_framework::record::TickRecord;
use mmt_framework::signals::Vec3;
use mmt_framework::world::solid::Solid;
use mmt_framework::world::{Shape, World};
use nalgebra::{Rotation3, UnitQuaternion};

/// The topic of the frame transforms (`foxglove.FrameTransforms`).
pub const TRANSFORMS: &str = "/foxglove/tf";
/// The topic of the scene (`foxglove.SceneUpdate`).
pub const SCENE: &str = "/foxglove/scene";

/// Rate of the moving parts' messages, Hz of run time: smooth to the eye
/// and a twentieth of the tick rate's volume.
pub const MOVING_HZ: f64 = 50.0;
/// Period of the world's objects, s.
const WORLD_PERIOD: f64 = 1.0;
/// Length of a force arrow per newton, m/N.
pub const ARROW_M_PER_N: f64 = 0.01;
/// Forces below this are not drawn, N.
const SMALLEST_ARROW: f64 = 0.05;

const SURFACE: Color = rgba(0.55, 0.62, 0.70, 0.85);
const CAVITY: Color = rgba(0.80, 0.64, 0.45, 0.85);
const GRASPED: Color = rgba(0.95, 0.55, 0.10, 1.0);
const PROXY: Color = rgba(0.20, 0.75, 0.35, 0.6);
const MEASURED: Color = rgba(0.85, 0.15, 0.15, 1.0);
const RENDERED: Color = rgba(0.15, 0.35, 0.90, 1.0);
const LABEL: Color = rgba(1.0, 1.0, 1.0, 1.0);

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

const FOREVER: Duration = Duration { sec: 0, nsec: 0 };

fn vector(v: &Vec3) -> Vector3 {
    Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn quaternion(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

/// A box's pose: its centre, and the rotation whose columns are its axes.
fn box_pose(solid: &Solid) -> Pose {
    let rotation = Rotation3::from_basis_unchecked(&solid.axes);
    Pose {
        position: vector(&solid.centre),
        orientation: quaternion(&UnitQuaternion::from_rotation_matrix(&rotation)),
    }
}

fn at(p: Vec3) -> Pose {
    Pose {
        position: vector(&p),
        orientation: Quaternion::IDENTITY,
    }
}

/// An arrow from the frame's origin along `force`, or none when it is too
/// small to see.
fn arrow(force: &Vec3, color: Color) -> Option<ArrowPrimitive> {
    let n = force.norm();
    if !n.is_finite() || n < SMALLEST_ARROW {
        return None;
    }
    let along = force / n;
    // +x onto the force; straight back is a half turn about z.
    let rotation = UnitQuaternion::rotation_between(&Vec3::x(), &along)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vec3::z_axis(), std::f64::consts::PI));
    let length = n * ARROW_M_PER_N;
    let head = (0.3 * length).min(0.015);
    Some(ArrowPrimitive {
        pose: Pose {
            position: vector(&Vec3::zeros()),
            orientation: quaternion(&rotation),
        },
        shaft_length: length - head,
        shaft_diameter: 0.004,
        head_length: head,
        head_diameter: 0.01,
        color,
    })
}

/// The start of the frame after the one time `t` (s) falls in, at `hz`
/// frames a second; a `t` a rounding error short of a frame's start is in
/// that frame, so that no frame is drawn twice.
pub(crate) fn next_frame(t: f64, hz: f64) -> f64 {
    ((t * hz + 1e-6).floor() + 1.0) / hz
}

fn entity(timestamp: Time, frame_id: &'static str, id: String) -> SceneEntity {
    SceneEntity {
        timestamp,
        frame_id,
        id,
        lifetime: FOREVER,
        frame_locked: true,
        metadata: Vec::new(),
        arrows: Vec::new(),
        cubes: Vec::new(),
        spheres: Vec::new(),
        cylinders: Vec::new(),
        lines: Vec::new(),
        triangles: Vec::new(),
        texts: Vec::new(),
        models: Vec::new(),
    }
}

/// One world object as drawn.
struct Object {
    id: String,
    submodel: String,
    parts: Vec<Solid>,
    color: Color,
    /// Where its label goes: above its top, m, world frame.
    label: Vec3,
}

/// The 3D view of a run, message by message.
pub struct Scene {
    objects: Vec<Object>,
    grasped: f64,
    next_moving: f64,
    next_world: f64,
}

impl Scene {
    /// The view of `world`.
    pub fn new(world: &World) -> Self {
        let objects = world
            .objects
            .iter()
            .map(|o| {
                let (lo, hi) = o.shape.bounds();
                Object {
                    id: o.id.clone(),
                    submodel: o.submodel.clone(),
                    parts: o.shape.parts(),
                    color: match o.shape {
                        Shape::Surface { .. } => SURFACE,
                        Shape::CavityBlock { .. } => CAVITY,
                    },
                    label: Vec3::new((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, hi[2] + 0.03),
                }
            })
            .collect();
        Scene {
            objects,
            grasped: world.grasped.size,
            next_moving: 0.0,
            next_world: 0.0,
        }
    }

    /// The messages due at record `r`, stamped `stamp` ns (the record's
    /// `log_time`): the frame transforms and the scene, or nothing between
    /// two frames of the view.
    pub fn due(&mut self, r: &TickRecord, stamp: u64) -> Option<(FrameTransforms, SceneUpdate)> {
        if r.t + 1e-9 < self.next_moving {
            return None;
        }
        self.next_moving = next_frame(r.t, MOVING_HZ);
        let time = Time::from_ns(stamp);
        let finite = |v: &Vec3| v.iter().all(|c| c.is_finite());
        let mut transforms = Vec::with_capacity(2);
        for (child, p) in [
            ("object", &r.remote.state.position),
            ("proxy", &r.virtual_position),
        ] {
            if finite(p) {
                transforms.push(FrameTransform {
                    timestamp: time,
                    parent_frame_id: "world",
                    child_frame_id: child,
                    translation: vector(p),
                    rotation: Quaternion::IDENTITY,
                });
            }
        }
        let mut entities = Vec::new();
        if r.t + 1e-9 >= self.next_world {
            self.next_world = next_frame(r.t, 1.0 / WORLD_PERIOD);
            entities.extend(self.objects.iter().map(|o| {
                let mut e = entity(time, "world", format!("world/{}", o.id));
                e.metadata.push(KeyValuePair {
                    key: "submodel".into(),
                    value: o.submodel.clone(),
                });
                e.cubes = o
                    .parts
                    .iter()
                    .map(|p| CubePrimitive {
                        pose: box_pose(p),
                        size: vector(&(p.half * 2.0)),
                        color: o.color,
                    })
                    .collect();
                e.texts.push(TextPrimitive {
                    pose: at(o.label),
                    billboard: true,
                    font_size: 14.0,
                    scale_invariant: true,
                    color: LABEL,
                    text: o.id.clone(),
                });
                e
            }));
        }
        let mut grasped = entity(time, "object", "grasped".into());
        grasped.cubes.push(CubePrimitive {
            pose: at(Vec3::zeros()),
            size: vector(&Vec3::repeat(self.grasped)),
            color: GRASPED,
        });
        let mut proxy = entity(time, "proxy", "proxy".into());
        proxy.spheres.push(SpherePrimitive {
            pose: at(Vec3::zeros()),
            size: vector(&Vec3::repeat(0.012)),
            color: PROXY,
        });
        let mut forces = entity(time, "object", "forces".into());
        forces
            .arrows
            .extend(arrow(&r.remote.state.wrench.force, MEASURED));
        forces.arrows.extend(arrow(&r.rendered.force, RENDERED));
        entities.extend([grasped, proxy, forces]);
        Some((
            FrameTransforms { transforms },
            SceneUpdate {
                deletions: Vec::new(),
                entities,
            },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_arrow_points_along_its_force_and_grows_with_it() {
        for f in [
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::new(-3.0, 0.0, 0.0),
            Vec3::new(1.0, -2.0, 0.5),
        ] {
            let a = arrow(&f, MEASURED).unwrap();
            let o = a.pose.orientation;
            let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o.w, o.x, o.y, o.z));
            let tip = q * Vec3::x();
            assert!((tip - f.normalize()).norm() < 1e-9, "{f}: {tip}");
            let length = a.shaft_length + a.head_length;
            assert!((length - f.norm() * ARROW_M_PER_N).abs() < 1e-12);
        }
        assert!(arrow(&Vec3::new(0.0, 0.0, 0.01), MEASURED).is_none());
        assert!(arrow(&Vec3::new(f64::NAN, 0.0, 1.0), MEASURED).is_none());
    }

    #[test]
    fn frames_at_1_khz_ticks_come_every_twenty_ticks() {
        let mut next = 0.0;
        let mut frames = 0;
        for k in 0..10_000 {
            let t = k as f64 * 1e-3;
            if t + 1e-9 >= next {
                frames += 1;
                next = next_frame(t, MOVING_HZ);
            }
        }
        assert_eq!(frames, 500);
    }

    #[test]
    fn a_turned_box_is_drawn_with_its_own_axes() {
        let (s, c) = 0.4f64.sin_cos();
        let solid = Solid {
            centre: Vec3::new(0.1, 0.2, 0.3),
            axes: [Vec3::new(c, s, 0.0), Vec3::new(-s, c, 0.0), Vec3::z()],
            half: Vec3::new(0.1, 0.05, 0.02),
        };
        let o = box_pose(&solid).orientation;
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o.w, o.x, o.y, o.z));
        for k in 0..3 {
            let mut e = Vec3::zeros();
            e[k] = 1.0;
            assert!((q * e - solid.axes[k]).norm() < 1e-12);
        }
    }
}
