//! The MuJoCo scene as MJCF text, built from the environment's `world`
//! section: the mesh-free FR3 of `plugins/franka/sim/fr3_meshfree.xml` (the
//! one arm model the franka-sim rehearsal loads too), a gripper and the
//! grasped object welded below its flange with an F/T sensor site between
//! them, and every world object as box geoms with its friction.
//!
//! Pure text: it is built and checked without the engine, so `mmt check` and
//! the default build's tests see the scene a `mujoco` build would load.
//!
//! Frames: the world frame is the robot base's (as in every environment
//! file); the flange frame is `fr3v2_link8`'s; the sensor site sits at the
//! flange on the gripper body, so MuJoCo's force sensor reads the force
//! between the flange and gripper plus object, as the Mini40 does (§6.1).

use mmt_framework::plugin::ObjectId;
use mmt_framework::world::solid::Solid;
use mmt_framework::world::World;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use std::fmt::Write;

/// The arm: MuJoCo Menagerie's fr3v2 kinematics, inertias, joint damping,
/// armature and friction, without meshes.
pub const ARM_MJCF: &str = include_str!("../../franka/sim/fr3_meshfree.xml");

/// The flange body of [`ARM_MJCF`], left empty there, that this scene fills.
const FLANGE: &str = r#"<body name="fr3v2_link8" pos="0 0 0.107"/>"#;

/// The joints' dry friction in [`ARM_MJCF`], N·m: the mechanical joint's.
pub const MODEL_JOINT_FRICTION: f64 = 0.2;

/// Name of the flange body.
pub const FLANGE_BODY: &str = "fr3v2_link8";
/// Name of the grasped object's body (and of its one geom).
pub const GRASPED: &str = "grasped";
/// Name of the force sensor at the flange (3 values, site frame).
pub const FT_FORCE: &str = "ft_force";
/// Name of the sensor site, on the gripper body at the flange.
pub const FT_SITE: &str = "ft";

/// Where the gripper's centre of mass sits below the flange, m (a Franka
/// Hand's is 4-6 cm along the flange axis).
const GRIPPER_COM: f64 = 0.05;
/// The gripper's extent for its inertia, m: a box of a Franka Hand's size.
const GRIPPER_BOX: [f64; 3] = [0.2, 0.06, 0.08];

/// The friction cone of every contact.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Cone {
    /// MuJoCo's elliptic cone: the friction limit μ F_n in every sliding
    /// direction, the Coulomb law the friction submodels identify.
    #[default]
    Elliptic,
    /// MuJoCo's default four-sided pyramid: its limit depends on the
    /// sliding direction (√2 μ F_n on a diagonal of the pyramid's edges).
    Pyramidal,
}

/// What the scene needs beside the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneSettings {
    /// Simulation step, s (one per tick).
    pub timestep: f64,
    /// Friction cone.
    pub cone: Cone,
    /// Time constant of the friction rows' velocity reference, s
    /// (`solreffriction` of every contact pair; see [`scene`]).
    pub friction_timeconst: f64,
    /// Ratio of the friction rows' impedance to the normal's (`impratio`).
    pub impratio: f64,
    /// Dry friction of each arm joint that the law's torques meet, N·m
    /// (MuJoCo's `frictionloss`; the arm model's own is [`MODEL_JOINT_FRICTION`]).
    pub joint_friction: f64,
    /// The object centre in the flange frame, m.
    pub grasp_offset: [f64; 3],
}

/// The scene's text and the geoms that stand for each world object.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The whole MJCF document.
    pub xml: String,
    /// Each world object's geom names, by [`ObjectId`].
    pub object_geoms: Vec<(String, ObjectId)>,
}

/// The geom name of part `part` of world object `object`.
fn part_name(object: usize, part: usize) -> String {
    format!("world{object}_part{part}")
}

/// MuJoCo's `w x y z` of an orthonormal frame's rotation.
fn quat(axes: &[nalgebra::Vector3<f64>; 3]) -> [f64; 4] {
    let m = Matrix3::from_columns(axes);
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    [q.w, q.i, q.j, q.k]
}

fn box_geom(out: &mut String, name: &str, solid: &Solid, mu: f64) {
    let c = solid.centre;
    let q = quat(&solid.axes);
    let h = solid.half;
    // Torsional and rolling friction stay MuJoCo's defaults; with the
    // default condim 3 they do not act.
    let _ = writeln!(
        out,
        r#"    <geom name="{name}" type="box" pos="{} {} {}" quat="{} {} {} {}" size="{} {} {}" friction="{mu} 0.005 0.0001"/>"#,
        c.x, c.y, c.z, q[0], q[1], q[2], q[3], h.x, h.y, h.z
    );
}

/// The flange filled: the gripper (gravity-compensated, as the real arm
/// compensates the configured load), the sensor site on it, and the
/// grasped object below it, not compensated, so its weight rests on the
/// sensor and on whatever it touches.
fn flange(world: &World, settings: &SceneSettings) -> String {
    let g = &world.grasped;
    let mut s = String::new();
    let _ = writeln!(s, r#"<body name="{FLANGE_BODY}" pos="0 0 0.107">"#);
    let _ = writeln!(s, r#"  <body name="gripper" gravcomp="1">"#);
    if g.gripper_mass > 0.0 {
        let [a, b, c] = GRIPPER_BOX;
        let m = g.gripper_mass;
        let _ = writeln!(
            s,
            r#"    <inertial pos="0 0 {GRIPPER_COM}" mass="{m}" diaginertia="{} {} {}"/>"#,
            m / 12.0 * (b * b + c * c),
            m / 12.0 * (a * a + c * c),
            m / 12.0 * (a * a + b * b)
        );
    }
    let _ = writeln!(s, r#"    <site name="{FT_SITE}" size="0.01"/>"#);
    let [ox, oy, oz] = settings.grasp_offset;
    let _ = writeln!(s, r#"    <body name="{GRASPED}" pos="{ox} {oy} {oz}">"#);
    let h = g.size / 2.0;
    // It collides through the explicit pairs of [`pairs`] only.
    let _ = writeln!(
        s,
        r#"      <geom name="{GRASPED}" type="box" size="{h} {h} {h}" mass="{}" contype="0" conaffinity="0"/>"#,
        g.mass
    );
    let _ = writeln!(s, "    </body>");
    let _ = writeln!(s, "  </body>");
    let _ = write!(s, "</body>");
    s
}

/// One explicit contact pair between the grasped object and each world
/// geom, with that object's μ and the friction rows' own `solreffriction`.
///
/// Why not MuJoCo's default contacts: its friction is velocity-level, the
/// friction rows of a contact asking for the deceleration `−b v`
/// (b ≈ 2/τ), and in its convex model the normal and friction rows are one
/// cost. With the default τ of 20 ms a sliding contact asks for more than
/// the cone allows and is given a larger normal force to allow more
/// friction: under the 400 N/m impedance and the arm's inertia the object
/// hops off the table at about 100 Hz while it slides at 5 cm/s, its
/// normal force swinging by ±3 N around 11 N (`tests/physics.rs`).
/// `friction_timeconst` (default 1 s) keeps the demand below the cone at
/// the strokes' speeds (normal force steady to 0.1 N at 5 cm/s, sliding μ
/// the geom's to 0.001), and a high `impratio` (default 100) keeps the
/// friction rows stiff against creep (a held object creeps at 0.1-0.4
/// mm/s).
///
/// What no τ removes: friction keeps the tangential velocity's own decay
/// at 1/τ, so where the robot decelerates the object faster than that (a
/// stroke's reversal, below about 30 mm/s here) MuJoCo's friction holds
/// the motion back from stopping, i.e. acts along it, up to μ F_n. Coulomb's
/// law, which the friction submodels assume, holds on this rig only in
/// gross sliding; docs/guide/two-engines.md measures what that does to identification.
fn pairs(world: &World, settings: &SceneSettings) -> String {
    let mut p = String::from("  <contact>\n");
    for (i, object) in world.objects.iter().enumerate() {
        let mu = object.friction.mu_k;
        for j in 0..object.shape.parts().len() {
            let _ = writeln!(
                p,
                r#"    <pair geom1="{GRASPED}" geom2="{}" friction="{mu} {mu} 0.005 0.0001 0.0001" solreffriction="{} 1"/>"#,
                part_name(i, j),
                settings.friction_timeconst
            );
        }
    }
    p.push_str("  </contact>\n  ");
    p
}

/// The scene of `world`, or why it cannot be built.
pub fn scene(world: &World, settings: &SceneSettings) -> Result<Scene, String> {
    if !(settings.timestep.is_finite() && settings.timestep > 0.0) {
        return Err(format!(
            "the step must be positive, not {} s",
            settings.timestep
        ));
    }
    if !(settings.joint_friction.is_finite() && settings.joint_friction >= 0.0) {
        return Err(format!(
            "the joint friction must be at least 0, not {} N m",
            settings.joint_friction
        ));
    }
    let model_friction = format!(r#"frictionloss="{MODEL_JOINT_FRICTION}""#);
    if !ARM_MJCF.contains(&model_friction) {
        return Err(format!("the arm model's joints have no {model_friction}"));
    }
    let mut arm = ARM_MJCF.replace(
        &model_friction,
        &format!(r#"frictionloss="{}""#, settings.joint_friction),
    );
    if !arm.contains(FLANGE) {
        return Err(format!(
            "the arm model has no empty flange body `{FLANGE}` to hold the gripper"
        ));
    }
    arm = arm.replace(FLANGE, &flange(world, settings));
    // The real arm compensates its links' weight (and the load it is told
    // of) itself; the law's torques then need no gravity term.
    arm = arm.replace(
        r#"<body name="fr3v2_link"#,
        r#"<body gravcomp="1" name="fr3v2_link"#,
    );
    let cone = match settings.cone {
        Cone::Elliptic => "elliptic",
        Cone::Pyramidal => "pyramidal",
    };
    for (what, v) in [
        ("friction time constant", settings.friction_timeconst),
        ("impratio", settings.impratio),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("the {what} must be positive, not {v}"));
        }
    }
    let option = format!(
        r#"<compiler angle="radian"/>
  <option timestep="{}" cone="{cone}" impratio="{}"/>"#,
        settings.timestep, settings.impratio
    );
    arm = arm.replacen(r#"<compiler angle="radian"/>"#, &option, 1);
    let mut geoms = String::new();
    let mut object_geoms = Vec::new();
    for (i, object) in world.objects.iter().enumerate() {
        for (j, part) in object.shape.parts().iter().enumerate() {
            let name = part_name(i, j);
            box_geom(&mut geoms, &name, part, object.friction.mu_k);
            object_geoms.push((name, i as ObjectId));
        }
    }
    let end = "</worldbody>";
    let at = arm
        .rfind(end)
        .ok_or_else(|| "the arm model has no </worldbody>".to_string())?;
    arm.insert_str(at, &geoms);
    let sensors = format!(
        r#"
  <sensor>
    <force name="{FT_FORCE}" site="{FT_SITE}"/>
  </sensor>"#
    );
    let at = arm.rfind(end).expect("just found") + end.len();
    arm.insert_str(at, &sensors);
    let keyframe = arm
        .rfind("<keyframe>")
        .ok_or_else(|| "the arm model has no <keyframe> (its home pose)".to_string())?;
    arm.insert_str(keyframe, &pairs(world, settings));
    Ok(Scene {
        xml: arm,
        object_geoms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use mmt_framework::world::{Friction, Grasped, Shape, WorldObject, FRANKA_REACH};

    /// The thesis lab (environments/thesis/lab.ron).
    fn lab() -> World {
        World {
            objects: vec![
                WorldObject {
                    id: "table".into(),
                    submodel: "table".into(),
                    shape: Shape::Surface {
                        top_centre: [0.5, 0.0, 0.0],
                        size: [0.8, 0.6],
                        thickness: 0.04,
                        normal: [0.0, 0.0, 1.0],
                        yaw: 0.0,
                    },
                    friction: Friction {
                        mu_s: 0.30,
                        mu_k: 0.23,
                    },
                },
                WorldObject {
                    id: "cavity_block".into(),
                    submodel: "cavity".into(),
                    shape: Shape::CavityBlock {
                        base_centre: [0.55, 0.2, 0.0],
                        size: [0.1, 0.1, 0.1],
                        pocket: [0.082, 0.082, 0.03],
                        yaw: 0.0,
                    },
                    friction: Friction {
                        mu_s: 0.35,
                        mu_k: 0.28,
                    },
                },
            ],
            grasped: Grasped::default(),
            robot_reach: FRANKA_REACH,
        }
    }

    fn settings() -> SceneSettings {
        SceneSettings {
            timestep: 0.001,
            cone: Cone::Elliptic,
            friction_timeconst: 1.0,
            impratio: 100.0,
            joint_friction: 0.0,
            grasp_offset: [0.0, 0.0, 0.1034],
        }
    }

    #[test]
    fn every_world_part_is_a_geom_with_its_objects_friction() {
        let world = lab();
        let scene = scene(&world, &settings()).unwrap();
        let parts: usize = world.objects.iter().map(|o| o.shape.parts().len()).sum();
        assert_eq!(scene.object_geoms.len(), parts);
        for (name, object) in &scene.object_geoms {
            let mu = world.objects[*object as usize].friction.mu_k;
            let line = scene
                .xml
                .lines()
                .find(|l| l.contains(&format!(r#"name="{name}""#)))
                .unwrap_or_else(|| panic!("no geom {name}"));
            assert!(line.contains(&format!(r#"friction="{mu} "#)), "{line}");
            let pair = scene
                .xml
                .lines()
                .find(|l| l.contains(&format!(r#"geom2="{name}""#)))
                .unwrap_or_else(|| panic!("no pair with {name}"));
            assert!(
                pair.contains(&format!(r#"friction="{mu} {mu} "#))
                    && pair.contains(r#"solreffriction="1 1""#),
                "{pair}"
            );
        }
    }

    #[test]
    fn the_arm_and_gripper_are_compensated_and_the_object_is_not() {
        let scene = scene(&lab(), &settings()).unwrap();
        for i in 1..=8 {
            assert!(
                scene
                    .xml
                    .contains(&format!(r#"<body gravcomp="1" name="fr3v2_link{i}""#)),
                "link {i}"
            );
        }
        assert!(scene.xml.contains(r#"<body name="gripper" gravcomp="1">"#));
        let object = scene
            .xml
            .lines()
            .find(|l| l.contains(r#"<body name="grasped""#))
            .unwrap();
        assert!(!object.contains("gravcomp"), "{object}");
        assert!(scene
            .xml
            .contains(r#"<option timestep="0.001" cone="elliptic" impratio="100"/>"#));
    }

    #[test]
    fn a_turned_part_keeps_its_axes() {
        let axes = [
            nalgebra::Vector3::new(0.0, 1.0, 0.0),
            nalgebra::Vector3::new(-1.0, 0.0, 0.0),
            nalgebra::Vector3::new(0.0, 0.0, 1.0),
        ];
        let [w, x, y, z] = quat(&axes);
        let half = std::f64::consts::FRAC_1_SQRT_2;
        assert!((w - half).abs() < 1e-12 && x.abs() < 1e-12 && y.abs() < 1e-12);
        assert!((z - half).abs() < 1e-12);
    }
}
