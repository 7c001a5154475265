//! The simulated rig with oriented geometry: a wall, a slope and a turned
//! pocket are built in rapier where the map says they are, and contact on
//! them measures what Coulomb friction predicts.

use mmt_framework::geometry::Geometry;
use mmt_framework::plugin::{SimulatedRobot, TrueZone};
use mmt_framework::signals::{Vec3, G};
use mmt_framework::world::{Friction, Grasped, Shape, World, WorldObject, FRANKA_REACH};

mod common;
use common::{quiet, Run};

const M: f64 = 0.35;
const FRICTION: Friction = Friction {
    mu_s: 0.30,
    mu_k: 0.25,
};

fn world_of(objects: Vec<(&str, Shape)>) -> World {
    World {
        objects: objects
            .into_iter()
            .map(|(id, shape)| WorldObject {
                id: id.into(),
                submodel: id.into(),
                shape,
                friction: FRICTION,
            })
            .collect(),
        grasped: Grasped::default(),
        robot_reach: FRANKA_REACH,
    }
}

/// A wall 300 mm high from z = 0.05, its face `side` of the origin along
/// y (at y = 0.3 side), facing back toward it.
fn wall(side: f64) -> Shape {
    Shape::Surface {
        top_centre: [0.5, 0.3 * side, 0.2],
        size: [0.4, 0.3],
        thickness: 0.02,
        normal: [0.0, -side, 0.0],
        yaw: 0.0,
    }
}

#[test]
fn pressed_against_a_wall_and_slid_along_it_the_sensor_measures_mu_times_the_push() {
    // Facing −y and facing +y: the second is the first turned by 180°
    // about a diagonal, which once lay flat as a shelf.
    for side in [1.0, -1.0] {
        let world = world_of(vec![("wall", wall(side))]);
        let Geometry::Plane(plane) = world.objects[0].shape.geometry(&world.grasped) else {
            panic!("a wall is a plane")
        };
        // The object's centre touches the wall 40 mm in front of its face.
        let contact = 0.26 * side;
        assert!(
            (plane.origin.y - contact).abs() < 1e-12,
            "{:?}",
            plane.origin
        );
        let push = 4.0 / 400.0 * side;
        let mut run = Run::new(world, Vec3::new(0.4, 0.2 * side, 0.2), quiet());
        run.go(Vec3::new(0.4, contact + push, 0.2), 0.05, 1.0);
        assert_eq!(
            run.robot.ground_truth().unwrap().zone,
            TrueZone::Surface,
            "pressed against the wall on side {side}"
        );
        let slide = run.go(Vec3::new(0.6, contact + push, 0.2), 0.04, 0.0);
        let window = slide.start + 1500..slide.end - 500;
        let f = run.mean_force(window.clone());
        // The robot pushes into the wall and carries the whole weight;
        // friction along the wall is μk times the push alone.
        assert!((f.y * side - 4.0).abs() < 0.3, "{side}: {f:?}");
        assert!((f.z - M * G).abs() < 0.05, "{side}: {f:?}");
        assert!(
            (f.x - FRICTION.mu_k * f.y.abs()).abs() < 0.05 * f.x,
            "{side}: {f:?}"
        );
        // The contact is where the map puts it.
        let y = run.log[window.clone()]
            .iter()
            .map(|s| s.position.y)
            .sum::<f64>()
            / window.len() as f64;
        assert!((y - contact).abs() < 5e-4, "{side}: {y}");
    }
}

#[test]
fn on_a_slope_the_object_rests_on_the_plane_the_map_gives() {
    let a = 15f64.to_radians();
    let normal = [-a.sin(), 0.0, a.cos()];
    let slope = Shape::Surface {
        top_centre: [0.5, 0.0, 0.1],
        size: [0.3, 0.3],
        thickness: 0.03,
        normal,
        yaw: 0.0,
    };
    let world = world_of(vec![("slope", slope)]);
    let Geometry::Plane(plane) = world.objects[0].shape.geometry(&world.grasped) else {
        panic!("a slope is a plane")
    };
    let rest = world.rest_height(0.5, 0.0).unwrap();
    // The cube rests on its edge, its centre 0.04 (sin + cos) off the face.
    assert!(
        (rest - (0.1 + 0.04 * (a.sin() + a.cos()) / a.cos())).abs() < 1e-9,
        "{rest}"
    );
    let press = 3.0 / 400.0;
    let mut run = Run::new(world, Vec3::new(0.5, 0.0, rest + 0.05), quiet());
    run.go(Vec3::new(0.5, 0.0, rest - press), 0.05, 1.5);
    assert_eq!(run.robot.ground_truth().unwrap().zone, TrueZone::Surface);
    let last = run.log.last().unwrap();
    let gap = plane.local_position(&last.position).z;
    assert!(gap.abs() < 1e-3, "{gap}");
}

#[test]
fn a_turned_pocket_holds_the_object_between_its_own_walls() {
    let yaw = 30f64.to_radians();
    let block = Shape::CavityBlock {
        base_centre: [0.5, 0.0, 0.0],
        size: [0.18, 0.18, 0.1],
        pocket: [0.12, 0.12, 0.04],
        yaw,
    };
    let world = world_of(vec![("pocket", block)]);
    let Geometry::Cavity(c) = world.objects[0].shape.geometry(&world.grasped) else {
        panic!("a cavity")
    };
    // 60 mm of pocket half width less the cube's 40 (cos + sin) mm.
    let clearance = 0.06 - 0.04 * (yaw.cos() + yaw.sin());
    assert!((c.clearance.x - clearance).abs() < 1e-12);
    let mut run = Run::new(world, Vec3::new(0.5, 0.0, 0.2), quiet());
    run.go(Vec3::new(0.5, 0.0, 0.1), 0.05, 0.5);
    assert_eq!(run.robot.ground_truth().unwrap().zone, TrueZone::Cavity);
    // Pushed 3 N past the wall along the pocket's x.
    let across = c.to_world(&Vec3::x());
    let target = Vec3::new(0.5, 0.0, 0.1) + across * (clearance + 3.0 / 400.0);
    run.go(target, 0.05, 1.0);
    let p = run.log.last().unwrap().position;
    let offset = c.offset(&p);
    assert!((offset.x - clearance).abs() < 1e-3, "{offset:?}");
    assert!(offset.y.abs() < 1e-3, "{offset:?}");
    let f = c.to_pocket(&run.mean_force(run.log.len() - 500..run.log.len()));
    assert!((f.x - 3.0).abs() < 0.3, "{f:?}");
}
