use super::*;
use crate::geometry::Plane;
use crate::mapping::apply_update;
use crate::signals::Vec2;

fn args(prior: Vec<MapObject>) -> LearnerArgs {
    LearnerArgs {
        prior,
        surface: 1,
        cavity: Some(2),
        contact_force: 1.5,
        debounce: 5,
        margin: 0.02,
        correction: 0.05,
        gripper_mass: 0.0,
    }
}

/// A still object of `m` kg at `p` held with `support` N from outside.
fn sample(p: Vec3, m: f64, support: Vec3) -> RemoteSample {
    let force = m * -GRAVITY - support;
    RemoteSample {
        t: 0.0,
        position: p,
        velocity: Vec3::zeros(),
        acceleration: Vec3::zeros(),
        wrench: crate::signals::Wrench {
            force,
            torque: Vec3::zeros(),
        },
    }
}

/// A free 0.35 kg object at `p` moving at `v`.
fn moving(p: Vec3, v: Vec3) -> RemoteSample {
    RemoteSample {
        velocity: v,
        ..sample(p, 0.35, Vec3::zeros())
    }
}

/// Holds a still 0.35 kg object at `p` against `support` for 50 ticks.
fn press(l: &mut MapLearner, p: Vec3, support: Vec3) {
    for _ in 0..50 {
        l.observe(&sample(p, 0.35, support), Some(0.35));
    }
}

#[test]
fn a_stroke_on_a_table_becomes_a_plane_at_its_height_and_a_revisit_matches_it() {
    let mut l = MapLearner::new(args(Vec::new()));
    for _ in 0..250 {
        assert!(!l.observe(
            &sample(Vec3::new(0.3, 0.0, 0.3), 0.35, Vec3::zeros()),
            Some(0.35)
        ));
    }
    for k in 0..200 {
        let p = Vec3::new(0.3 + k as f64 * 1e-3, (k as f64 / 20.0).sin() * 0.02, 0.04);
        l.observe(&sample(p, 0.35, Vec3::new(0.0, 0.0, 3.4)), Some(0.0));
    }
    let [MapObject {
        geometry: Geometry::Plane(plane),
        submodel: 1,
        object: 0,
    }] = l.map()
    else {
        panic!("{:?}", l.map())
    };
    assert!(plane.normal.angle(&Vec3::z()) < 1e-6);
    assert!((plane.origin.z - 0.04).abs() < 1e-9);
    // Lift off, then touch down again further along: the same object.
    for _ in 0..250 {
        l.observe(
            &sample(Vec3::new(0.5, 0.0, 0.2), 0.35, Vec3::zeros()),
            Some(0.35),
        );
    }
    press(
        &mut l,
        Vec3::new(0.51, 0.01, 0.0401),
        Vec3::new(0.0, 0.0, 3.0),
    );
    assert_eq!(l.map().len(), 1, "{:?}", l.map());
    assert_eq!(l.next_update().map(|m| m.object), Some(0));
}

#[test]
fn a_wrong_given_table_is_moved_onto_the_touched_one() {
    let given = MapObject {
        object: 0,
        submodel: 1,
        geometry: Geometry::Plane(Plane::horizontal(
            Vec3::new(0.5, 0.0, 0.06),
            Vec2::new(0.4, 0.3),
        )),
    };
    let mut l = MapLearner::new(args(vec![given]));
    for _ in 0..250 {
        l.observe(
            &sample(Vec3::new(0.3, 0.0, 0.3), 0.35, Vec3::zeros()),
            Some(0.35),
        );
    }
    assert_eq!(l.next_update(), None, "nothing taught yet");
    for k in 0..100 {
        let p = Vec3::new(0.3 + k as f64 * 1e-3, 0.0, 0.04);
        l.observe(&sample(p, 0.35, Vec3::new(0.0, 0.0, 3.4)), Some(0.35));
    }
    let [MapObject {
        geometry: Geometry::Plane(plane),
        object: 0,
        ..
    }] = l.map()
    else {
        panic!("{:?}", l.map())
    };
    assert!((plane.origin.z - 0.04).abs() < 1e-9);
    assert_eq!(
        plane.half_extents,
        Vec2::new(0.4, 0.3),
        "the given extents are kept"
    );
}

#[test]
fn walls_below_a_rim_make_a_cavity_and_the_floor_felt_before_them_is_absorbed() {
    let mut l = MapLearner::new(args(Vec::new()));
    let at = |x: f64, y: f64, z: f64| Vec3::new(x, y, z);
    for _ in 0..250 {
        l.observe(&sample(at(0.55, 0.2, 0.2), 0.35, Vec3::zeros()), Some(0.35));
    }
    press(&mut l, at(0.55, 0.2, 0.11), Vec3::new(0.0, 0.0, 3.4));
    assert!(matches!(
        l.map(),
        [MapObject {
            geometry: Geometry::Plane(_),
            ..
        }]
    ));
    press(&mut l, at(0.551, 0.2, 0.115), Vec3::new(-3.0, 0.0, 0.0));
    let [MapObject {
        geometry: Geometry::Cavity(c),
        submodel: 2,
        ..
    }] = l.map()
    else {
        panic!("{:?}", l.map())
    };
    assert!((c.centre.x - 0.55).abs() < 1e-9 && (c.clearance.x - 0.001).abs() < 1e-9);
    let updates: Vec<_> = (0..2).filter_map(|_| l.next_update()).collect();
    assert!(
        updates.iter().any(|u| u.geometry == Geometry::Free),
        "{updates:?}"
    );
    let mut local = Vec::with_capacity(4);
    for u in &updates {
        apply_update(&mut local, u, 4);
    }
    assert_eq!(local.len(), 1);
}

#[test]
fn a_sideways_push_is_a_pocket_wall_after_a_descent_and_a_wall_after_coming_across() {
    let mut l = MapLearner::new(args(Vec::new()));
    // Across to a wall at y = -0.18 (the object's centre), then pushed into it.
    for k in 0..300 {
        let p = Vec3::new(0.38, -0.10 - 0.08 * (k as f64 / 300.0), 0.16);
        l.observe(&sample(p, 0.35, Vec3::zeros()), Some(0.35));
    }
    for k in 0..100 {
        let p = Vec3::new(0.38 + k as f64 * 1e-3, -0.18, 0.16);
        l.observe(&sample(p, 0.35, Vec3::new(0.0, 3.0, 0.0)), Some(0.35));
    }
    let [MapObject {
        geometry: Geometry::Plane(wall),
        submodel: 1,
        ..
    }] = l.map()
    else {
        panic!("a wall: {:?}", l.map())
    };
    assert!(wall.normal.angle(&Vec3::y()) < 1e-6, "{wall:?}");
    // Lowered 60 mm into a pocket, then pushed into its +x wall.
    for k in 0..300 {
        let p = Vec3::new(0.55, 0.2, 0.18 - 0.06 * (k as f64 / 300.0));
        l.observe(&sample(p, 0.35, Vec3::zeros()), Some(0.35));
    }
    press(
        &mut l,
        Vec3::new(0.551, 0.2, 0.12),
        Vec3::new(-3.0, 0.0, 0.0),
    );
    assert!(
        matches!(
            l.map(),
            [
                _,
                MapObject {
                    geometry: Geometry::Cavity(_),
                    submodel: 2,
                    ..
                }
            ]
        ),
        "{:?}",
        l.map()
    );
}

#[test]
fn a_pocket_is_mirrored_about_where_the_object_went_down_not_where_it_met_a_wall() {
    let mut l = MapLearner::new(args(Vec::new()));
    // Lowered at 30 mm/s into a pocket centred on x = 0.55 with 2 mm
    // of play a side ...
    for k in 0..3000 {
        let p = Vec3::new(0.55, 0.2, 0.2 - 0.03 * k as f64 * 1e-3);
        l.observe(&moving(p, Vec3::new(0.0, 0.0, -0.03)), Some(0.35));
    }
    // ... then moved across to its +x wall at 10 mm/s, sagging 1.5 mm
    // on the way, and pushed into it.
    for k in 0..200 {
        let s = k as f64 / 200.0;
        let p = Vec3::new(0.55 + 0.002 * s, 0.2, 0.11 - 0.0015 * s);
        l.observe(&moving(p, Vec3::new(0.01, 0.0, -0.0075)), Some(0.35));
    }
    press(
        &mut l,
        Vec3::new(0.552, 0.2, 0.1085),
        Vec3::new(-3.0, 0.0, 0.0),
    );
    let [MapObject {
        geometry: Geometry::Cavity(c),
        ..
    }] = l.map()
    else {
        panic!("{:?}", l.map())
    };
    // The wall not felt (-x) is mirrored about x = 0.55: at 0.548, not
    // at 0.552 as it would be about where the wall was met.
    assert!((c.centre.x - 0.55).abs() < 1e-6, "{c:?}");
    assert!((c.clearance.x - 0.002).abs() < 1e-6, "{c:?}");
    assert!((c.centre.y - 0.2).abs() < 1e-6, "{c:?}");
}

#[test]
fn a_pocket_approached_on_a_slant_is_a_pocket_when_its_wall_is_met_across() {
    let mut l = MapLearner::new(args(Vec::new()));
    // Down a slant onto the pocket's axis (x = 0.55): columns begin
    // every 30 mm across it, the last at x = 0.52 ...
    for k in 0..=1000 {
        let s = k as f64 / 1000.0;
        let p = Vec3::new(0.46 + 0.09 * s, 0.2, 0.3 - 0.08 * s);
        l.observe(&moving(p, Vec3::new(0.05, 0.0, -0.04)), Some(0.35));
    }
    // ... straight down into it, then 1.5 mm across to its +x wall,
    // more than 30 mm from where the slant's last column began.
    for k in 0..3000 {
        let p = Vec3::new(0.55, 0.2, 0.22 - 0.03 * k as f64 * 1e-3);
        l.observe(&moving(p, Vec3::new(0.0, 0.0, -0.03)), Some(0.35));
    }
    for k in 0..150 {
        let p = Vec3::new(0.55 + 1e-5 * k as f64, 0.2, 0.13);
        l.observe(&moving(p, Vec3::new(0.01, 0.0, 0.0)), Some(0.35));
    }
    press(
        &mut l,
        Vec3::new(0.5515, 0.2, 0.13),
        Vec3::new(-3.0, 0.0, 0.0),
    );
    assert!(
        matches!(
            l.map(),
            [MapObject {
                geometry: Geometry::Cavity(_),
                submodel: 2,
                ..
            }]
        ),
        "a pocket, not a wall: {:?}",
        l.map()
    );
}

#[test]
fn an_unsettled_mass_is_no_contact() {
    // The free estimate still moving from its initial 0.5 kg toward 0.8.
    let mut l = MapLearner::new(args(Vec::new()));
    for k in 0..400 {
        let m = 0.5 + 0.3 * (k as f64 / 400.0);
        l.observe(
            &sample(Vec3::new(0.3, 0.0, 0.3), 0.8, Vec3::zeros()),
            Some(m),
        );
    }
    assert!(l.map().is_empty(), "{:?}", l.map());
}

#[test]
fn no_mass_yet_no_contact() {
    let mut l = MapLearner::new(args(Vec::new()));
    for _ in 0..50 {
        assert!(!l.observe(
            &sample(Vec3::new(0.3, 0.0, 0.04), 0.35, Vec3::z() * 3.0),
            None
        ));
    }
    assert!(l.map().is_empty());
}

/// Under `gating: All` the free estimator runs on through a contact and
/// comes back to the object's mass slowly afterwards; a look pair within
/// MASS_SETTLED on its way (0.51 kg for 0.60) must not become the mass,
/// or free flight reads as a support and is learned as a surface in the air.
#[test]
fn a_mass_held_through_a_contact_stands_until_the_free_estimate_is_back_to_it() {
    let m = 0.6;
    let mut l = MapLearner::new(args(Vec::new()));
    let high = Vec3::new(0.3, 0.0, 0.3);
    for _ in 0..250 {
        l.observe(&sample(high, m, Vec3::zeros()), Some(m));
    }
    assert_eq!(l.free_mass(), Some(m));
    // A table contact, through which the free estimate fits the support.
    for k in 0..300 {
        let p = Vec3::new(0.3 + k as f64 * 1e-4, 0.0, 0.04);
        l.observe(&sample(p, m, Vec3::new(0.0, 0.0, 4.0)), Some(0.05));
    }
    assert_eq!(l.map().len(), 1, "{:?}", l.map());
    // Free again: the estimate comes back at 1 % of its error per tick,
    // so slowly that it crosses 0.51 kg with two looks within 2 %.
    let mut estimate = 0.05;
    for _ in 0..3000 {
        estimate += (m - estimate) * 0.001;
        l.observe(&sample(high, m, Vec3::zeros()), Some(estimate));
        assert_eq!(
            l.map().len(),
            1,
            "a surface learned in free flight: {:?}",
            l.map()
        );
        let held = l.free_mass().unwrap();
        assert!(
            (held - m).abs() <= 0.02 * m,
            "mass {held} while the estimate is {estimate}"
        );
    }
}
