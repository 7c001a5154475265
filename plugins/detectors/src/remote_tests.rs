//! The remote detector's force evidence: the level thresholds of the thesis
//! and the CUSUM on the free-space residual.

use super::*;
use mmt_framework::geometry::{Cavity, Plane};
use mmt_framework::plugin::MapObject;
use mmt_framework::signals::{Vec2, Vec3, Wrench};

const TABLE: SubmodelId = 1;
const CAVITY: SubmodelId = 2;

fn map() -> [MapObject; 2] {
    [
        MapObject {
            object: 0,
            submodel: TABLE,
            geometry: Geometry::Plane(Plane::horizontal(
                Vec3::new(0.5, 0.0, 0.04),
                Vec2::new(0.4, 0.3),
            )),
        },
        MapObject {
            object: 1,
            submodel: CAVITY,
            geometry: Geometry::Cavity(Cavity {
                centre: Vec2::new(0.55, 0.2),
                clearance: Vec2::new(0.001, 0.001),
                top: 0.14,
                floor: 0.11,
                yaw: 0.0,
            }),
        },
    ]
}

fn detector(departure: Option<Departure>) -> RemoteTransition {
    let config = RemoteTransitionConfig {
        departure,
        ..RemoteTransitionConfig::default()
    };
    let args = DetectorArgs {
        rate_hz: 1000.0,
        free_submodel: 0,
    };
    RemoteTransition::configure(config, &args).unwrap()
}

const TEST: Departure = Departure {
    bound: 0.3,
    alarm: 0.003,
};

/// Runs `ticks` ticks at 1 kHz, still at `position`, measuring `force` and
/// with the free residual `residual(k)`; returns the first detection's
/// tick and submodel.
fn first_detection(
    d: &mut RemoteTransition,
    position: Vec3,
    force: Vec3,
    residual: impl Fn(usize) -> Option<Vec3>,
    ticks: usize,
) -> Option<(usize, SubmodelId)> {
    let map = map();
    (0..ticks).find_map(|k| {
        d.observe(&DetectorInput {
            t: k as f64 * 1e-3,
            position,
            velocity: Vec3::zeros(),
            wrench: Wrench {
                force,
                torque: Vec3::zeros(),
            },
            current: Some(0),
            map: &map,
            free_residual: residual(k),
        })
        .map(|found| (k, found.submodel))
    })
}

/// Uniform noise in ±`amplitude` from a fixed linear congruential generator.
fn noise(k: usize, amplitude: f64) -> f64 {
    let state = (k as u64 + 1)
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let u = (state >> 11) as f64 / (1u64 << 53) as f64;
    amplitude * (2.0 * u - 1.0)
}

#[test]
fn a_heavy_object_set_down_gently_is_detected_by_its_departure_not_by_the_level() {
    // 0.8 kg (7.85 N) resting on the table with the robot still carrying
    // 3 N: the support took 4.85 N more than the free model predicts from
    // tick 100 on.
    let on_table = Vec3::new(0.5, 0.0, 0.04);
    let carried = Vec3::new(0.0, 0.0, 3.0);
    let residual = |k: usize| Some(Vec3::new(0.0, 0.0, if k < 100 { 0.0 } else { -4.85 }));
    assert_eq!(
        first_detection(&mut detector(None), on_table, carried, residual, 2000),
        None,
        "the level thresholds wait for the support to carry all but 1 N"
    );
    let (k, submodel) =
        first_detection(&mut detector(Some(TEST)), on_table, carried, residual, 2000).unwrap();
    assert_eq!(submodel, TABLE);
    assert!((100..=102).contains(&k), "detected at tick {k}");
}

#[test]
fn free_space_residual_within_the_bound_never_detects_near_a_surface() {
    // 30 s hovering 5 mm above the table with the weight carried and the
    // free model's residual ±0.16 N per axis (at most 0.28 N in norm), below
    // the 0.3 N bound.
    let hovering = Vec3::new(0.5, 0.0, 0.045);
    let carried = Vec3::new(0.0, 0.0, 3.43);
    let residual = |k: usize| {
        Some(Vec3::new(
            noise(3 * k, 0.16),
            noise(3 * k + 1, 0.16),
            noise(3 * k + 2, 0.16),
        ))
    };
    assert_eq!(
        first_detection(
            &mut detector(Some(TEST)),
            hovering,
            carried,
            residual,
            30_000
        ),
        None
    );
}

#[test]
fn a_rim_graze_on_entering_a_pocket_confirms_the_cavity() {
    // Just below the upper limit, in the column, weight carried, no wall
    // force: the rim takes 0.9 N for 25 ms.
    let entering = Vec3::new(0.55, 0.2, 0.1399);
    let carried = Vec3::new(0.0, 0.0, 2.5);
    let graze = |k: usize| {
        Some(Vec3::new(
            0.0,
            0.0,
            if (50..75).contains(&k) { -0.9 } else { 0.0 },
        ))
    };
    assert_eq!(
        first_detection(&mut detector(None), entering, carried, graze, 1000),
        None
    );
    let (k, submodel) =
        first_detection(&mut detector(Some(TEST)), entering, carried, graze, 1000).unwrap();
    assert_eq!(submodel, CAVITY);
    assert!((54..=56).contains(&k), "detected at tick {k}");
}

#[test]
fn without_a_residual_the_departure_test_keeps_nothing() {
    // The free model stopped (a contact regime under `Detected` gating):
    // a residual that accumulated before a gap does not carry over it.
    let on_table = Vec3::new(0.5, 0.0, 0.04);
    let carried = Vec3::new(0.0, 0.0, 3.0);
    let residual = |k: usize| match k {
        0..=1 => Some(Vec3::new(0.0, 0.0, -1.5)),
        2..=99 => None,
        _ => Some(Vec3::new(0.0, 0.0, -1.5)),
    };
    // 2 ms at 1.2 N excess is 0.0024 N·s, short of the alarm; without the
    // reset the first tick after the gap would pass it (0.0036 N·s), with it
    // the third does.
    let (k, _) =
        first_detection(&mut detector(Some(TEST)), on_table, carried, residual, 200).unwrap();
    assert_eq!(k, 102);
}

/// One tick at `p` moving at `v`, measuring `force`, over `map`.
fn tick(
    d: &mut RemoteTransition,
    map: &[MapObject],
    p: Vec3,
    v: Vec3,
    force: Vec3,
    residual: Option<Vec3>,
) -> Option<Detection> {
    d.observe(&DetectorInput {
        t: 0.0,
        position: p,
        velocity: v,
        wrench: Wrench {
            force,
            torque: Vec3::zeros(),
        },
        current: None,
        map,
        free_residual: residual,
    })
}

/// The pocket's rim learned as a surface (object 2), and the pocket (object 1).
fn rim_and_pocket() -> [MapObject; 2] {
    let [_, pocket] = map();
    let rim = MapObject {
        object: 2,
        submodel: TABLE,
        geometry: Geometry::Plane(Plane::horizontal(
            Vec3::new(0.548, 0.2, 0.1398),
            Vec2::new(0.02, 0.02),
        )),
    };
    [rim, pocket]
}

/// Lands on the rim of `rim_and_pocket` and returns the detector on it.
fn on_the_rim() -> RemoteTransition {
    let mut d = detector(Some(TEST));
    let map = rim_and_pocket();
    let rim = Vec3::new(0.548, 0.2, 0.1398);
    let pressed = Some(Vec3::new(0.0, 0.0, -2.0));
    let landed =
        (0..50).find_map(|_| tick(&mut d, &map, rim, Vec3::zeros(), Vec3::z() * 1.4, pressed));
    assert_eq!(
        landed.map(|d| (d.transition, d.object)),
        Some((Transition::FreeToSurface, Some(2)))
    );
    d
}

#[test]
fn a_surface_that_leaves_the_map_hands_the_regime_to_what_is_there() {
    // The rim's surface absorbed into the pocket the object then slid into
    // (the learner's map, as on MuJoCo where an approach 1.6 mm off lands
    // on the rim): the detector is not left on an object the map no longer
    // has, it finds the pocket.
    let mut d = on_the_rim();
    let [_, pocket] = rim_and_pocket();
    let in_pocket = Vec3::new(0.55, 0.2, 0.125);
    let wall = Vec3::new(2.0, 0.0, 3.4);
    let found: Vec<_> = (0..100)
        .filter_map(|_| tick(&mut d, &[pocket], in_pocket, Vec3::zeros(), wall, None))
        .map(|d| (d.transition, d.object))
        .collect();
    assert_eq!(
        found.last(),
        Some(&(Transition::FreeToCavity, Some(1))),
        "{found:?}"
    );
    // With nothing else where the object is, it is free at once.
    let mut d = on_the_rim();
    let free = Vec3::new(0.3, 0.0, 0.3);
    let found = tick(
        &mut d,
        &[pocket],
        free,
        Vec3::zeros(),
        Vec3::z() * 3.4,
        None,
    );
    assert_eq!(found.map(|d| d.transition), Some(Transition::SurfaceToFree));
}

#[test]
fn going_below_a_surface_by_its_band_is_leaving_it() {
    // Off the rim's edge into the pocket, weight carried, going down.
    let mut d = on_the_rim();
    let map = rim_and_pocket();
    let below = Vec3::new(0.548, 0.2, 0.1398 - 0.015);
    let found = (0..20).find_map(|_| {
        tick(
            &mut d,
            &map,
            below,
            Vec3::new(0.0, 0.0, -0.05),
            Vec3::z() * 3.4,
            None,
        )
    });
    assert_eq!(found.map(|d| d.transition), Some(Transition::SurfaceToFree));
}
