//! Each built-in submodel's regression recovers its own parameters, and its
//! rendering reproduces eq. 5.2-5.7 on hand-computed cases.

use mmt_framework::geometry::{Cavity, Geometry, Placement, Plane};
use mmt_framework::plugin::{
    Estimator, EstimatorArgs, Regression, Submodel, SubmodelArgs, MAX_CHANNELS,
};
use mmt_framework::registry::{EstimatorFamily, Registry, SubmodelFamily};
use mmt_framework::signals::{MasterMotion, RemoteSample, Vec2, Vec3, Wrench, G, GRAVITY};
use rand::{rngs::StdRng, Rng, SeedableRng};

const GRIPPER: f64 = 0.7;

fn registry() -> Registry {
    mmt_all::registry().unwrap()
}

fn submodel(kind: &str, params: &str) -> Box<dyn Submodel> {
    registry()
        .build::<SubmodelFamily>(kind, params, &SubmodelArgs::default())
        .unwrap()
        .into_inner()
        .unwrap()
}

/// Feeds `samples` through one estimator per channel and returns each channel's θ.
fn identify(
    model: &mut dyn Submodel,
    placement: &Placement,
    samples: &[RemoteSample],
) -> Vec<Vec<f64>> {
    let reg = registry();
    let n = model.parameters().len();
    let channels = model.channels().len();
    let args = EstimatorArgs {
        parameters: n,
        rate_hz: 1000.0,
    };
    let mut estimators: Vec<Box<dyn Estimator>> = (0..channels)
        .map(|_| {
            let mut e = reg
                .build::<EstimatorFamily>(
                    "rls",
                    "(lambda: 0.999, initial_covariance: 1000.0)",
                    &args,
                )
                .unwrap()
                .into_inner()
                .unwrap();
            e.reset(model.initial_parameters());
            e
        })
        .collect();
    let mut rows = [Regression::default(); MAX_CHANNELS];
    for s in samples {
        model.regress(s, placement, &mut rows[..channels]);
        // As the runtime does: an uninformative row is not passed on.
        for (e, r) in estimators
            .iter_mut()
            .zip(&rows)
            .filter(|(_, r)| r.y.is_finite())
        {
            e.update(&r.phi[..n], r.y);
        }
    }
    estimators.iter().map(|e| e.theta().to_vec()).collect()
}

fn assert_close(theta: &[f64], truth: &[f64], tol: f64) {
    for (t, want) in theta.iter().zip(truth) {
        assert!(
            (t - want).abs() < tol,
            "estimate {theta:?}, truth {truth:?}"
        );
    }
}

/// A random sign with a speed well outside the dead band.
fn speed(rng: &mut StdRng) -> f64 {
    let s = rng.random_range(0.01..0.1);
    if rng.random_bool(0.5) {
        s
    } else {
        -s
    }
}

#[test]
fn inertial_regression_recovers_the_object_mass() {
    let (m, mut rng) = (0.35, StdRng::seed_from_u64(1));
    let samples: Vec<RemoteSample> = (0..3000)
        .map(|k| {
            let a = Vec3::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
            );
            // Biased sensor: object weight and inertia, gripper inertia only (B.1).
            let f = (a - Vec3::new(0.0, 0.0, -G)) * m + a * GRIPPER;
            RemoteSample {
                t: k as f64 * 1e-3,
                acceleration: a,
                wrench: Wrench {
                    force: f,
                    torque: Vec3::zeros(),
                },
                ..Default::default()
            }
        })
        .collect();
    let mut model = submodel("inertial", "()");
    for theta in identify(model.as_mut(), &Placement::FREE, &samples) {
        assert_close(&theta, &[m], 1e-6);
    }
}

#[test]
fn planar_regression_recovers_mass_and_friction_on_a_tilted_plane_with_the_weight_along_it() {
    let (m, mu, mut rng) = (0.35, 0.23, StdRng::seed_from_u64(2));
    let normal = Vec3::new(0.0, -0.3, 1.0).normalize();
    let tangent = Vec3::x();
    let plane = Plane {
        origin: Vec3::new(0.5, 0.0, 0.04),
        normal,
        tangent,
        half_extents: Vec2::new(0.4, 0.3),
    };
    let samples: Vec<RemoteSample> = (0..3000)
        .map(|k| {
            let a_s = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                0.0,
            );
            let v_s = Vec3::new(speed(&mut rng), speed(&mut rng), 0.0);
            let press = rng.random_range(2.0..8.0);
            // The weight's share along the tilted plane is carried by the
            // robot as part of m (a − g).
            let g_s = plane.to_surface(&GRAVITY);
            let f_s = Vec3::new(
                m * (a_s.x - g_s.x) + mu * press * v_s.x.signum() + GRIPPER * a_s.x,
                m * (a_s.y - g_s.y) + mu * press * v_s.y.signum() + GRIPPER * a_s.y,
                -press,
            );
            RemoteSample {
                t: k as f64 * 1e-3,
                velocity: plane.to_world(&v_s),
                acceleration: plane.to_world(&a_s),
                wrench: Wrench {
                    force: plane.to_world(&f_s),
                    torque: Vec3::zeros(),
                },
                ..Default::default()
            }
        })
        .collect();
    // B.2 as the thesis writes it: the measured normal force, the mass
    // estimated, friction per axis (what these samples were made with).
    let mut model = submodel(
        "planar_friction",
        "(normal_load: Measured, mass: Estimated, friction_direction: PerAxis)",
    );
    let placement = Placement {
        geometry: Geometry::Plane(plane),
        anchor: plane.origin,
    };
    let thetas = identify(model.as_mut(), &placement, &samples);
    assert_eq!(thetas.len(), 2);
    for theta in thetas {
        assert_close(&theta, &[m, mu], 1e-6);
    }
}

/// 3000 samples of an object of mass `m` sliding on the level table of
/// [`table`] mostly along x, pressed with 2-8 N, its friction (the force
/// the robot applies against it) `friction(v, a, press)`.
fn sliding_on_the_table(
    seed: u64,
    m: f64,
    friction: impl Fn(&Vec3, &Vec3, f64) -> Vec3,
) -> Vec<RemoteSample> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..3000)
        .map(|k| {
            let a = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                0.0,
            );
            let v = Vec3::new(speed(&mut rng), 0.2 * speed(&mut rng), 0.0);
            let press = rng.random_range(2.0..8.0);
            let friction = friction(&v, &a, press);
            RemoteSample {
                t: k as f64 * 1e-3,
                velocity: v,
                acceleration: a,
                wrench: Wrench {
                    force: Vec3::new(
                        m * a.x + friction.x + GRIPPER * a.x,
                        m * a.y + friction.y + GRIPPER * a.y,
                        -press,
                    ),
                    torque: Vec3::zeros(),
                },
                ..Default::default()
            }
        })
        .collect()
}

/// Isotropic Coulomb friction, μ N along −v_t / |v_t|, as the rig and the
/// proxy have it: sliding mostly along x with a small drift in y.
#[test]
fn friction_along_the_velocity_is_recovered_where_per_axis_signs_are_not() {
    let (m, mu) = (0.35, 0.23);
    let samples = sliding_on_the_table(4, m, |v, _, press| v / v.norm() * mu * press);
    let placement = table();
    let params = "(normal_load: Measured, mass: Estimated, velocity_deadband: 0.002)";
    let mut model = submodel("planar_friction", params);
    for theta in identify(model.as_mut(), &placement, &samples) {
        assert_close(&theta, &[m, mu], 1e-6);
    }
    // Per-axis signs ask the drifting y axis for the whole μ N.
    let params = "(normal_load: Measured, mass: Estimated, friction_direction: PerAxis)";
    let mut model = submodel("planar_friction", params);
    let y = &identify(model.as_mut(), &placement, &samples)[1];
    assert!(y[1] < 0.8 * mu, "{y:?}");
}

/// Friction as a velocity-level contact (MuJoCo's) gives it where the
/// object slows down faster than its rows let the sliding velocity decay:
/// along the motion. Speeding up or steady, it is Coulomb's.
fn velocity_level_friction(v: &Vec3, a: &Vec3, mu: f64, load: f64) -> Vec3 {
    let against = v / v.norm() * mu * load;
    if v.dot(a) >= 0.0 {
        against
    } else {
        -against
    }
}

#[test]
fn slowing_samples_where_a_contact_model_departs_from_coulomb_are_left_out() {
    let (m, mu) = (0.35, 0.23);
    let samples =
        sliding_on_the_table(7, m, |v, a, press| velocity_level_friction(v, a, mu, press));
    let placement = table();
    let params = "(normal_load: Measured, mass: Estimated)";
    let mut model = submodel("planar_friction", params);
    for theta in identify(model.as_mut(), &placement, &samples) {
        assert_close(&theta, &[m, mu], 1e-6);
    }
    // Every sample (the thesis): the slowing ones pull μ toward zero.
    let params = "(normal_load: Measured, mass: Estimated, friction_samples: All)";
    let mut model = submodel("planar_friction", params);
    let x = &identify(model.as_mut(), &placement, &samples)[0];
    assert!(x[1] < 0.5 * mu, "{x:?}");
    // The cavity's walls, rubbed up and down.
    let walls: Vec<RemoteSample> = samples
        .iter()
        .map(|s| {
            let (vz, az) = (s.velocity.x, s.acceleration.x);
            let load = 3.0;
            let friction =
                velocity_level_friction(&Vec3::z().scale(vz), &Vec3::z().scale(az), 0.28, load);
            RemoteSample {
                velocity: Vec3::new(0.0, 0.0, vz),
                acceleration: Vec3::new(0.0, 0.0, az),
                wrench: Wrench {
                    force: Vec3::new(load, 0.0, m * (az + G) + friction.z + GRIPPER * az),
                    torque: Vec3::zeros(),
                },
                ..*s
            }
        })
        .collect();
    for (params, right) in [
        ("(mass: Estimated)", true),
        ("(mass: Estimated, friction_samples: All)", false),
    ] {
        let mut model = submodel("cavity_friction", params);
        let z = &identify(model.as_mut(), &Placement::FREE, &walls)[0];
        assert_eq!((z[1] - 0.28).abs() < 1e-6, right, "{params}: {z:?}");
    }
}

#[test]
fn cavity_regression_recovers_mass_and_friction() {
    let (m, mu, mut rng) = (0.35, 0.28, StdRng::seed_from_u64(3));
    let samples: Vec<RemoteSample> = (0..3000)
        .map(|k| {
            let az = rng.random_range(-1.0..1.0);
            let vz = speed(&mut rng);
            let (fx, fy): (f64, f64) = (rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0));
            let fz = m * (az + G) + mu * vz.signum() * (fx * fx + fy * fy).sqrt() + GRIPPER * az;
            RemoteSample {
                t: k as f64 * 1e-3,
                velocity: Vec3::new(0.0, 0.0, vz),
                acceleration: Vec3::new(0.0, 0.0, az),
                wrench: Wrench {
                    force: Vec3::new(fx, fy, fz),
                    torque: Vec3::zeros(),
                },
                ..Default::default()
            }
        })
        .collect();
    // B.3 as the thesis writes it.
    let mut model = submodel("cavity_friction", "(wall_load: Combined, mass: Estimated)");
    let thetas = identify(model.as_mut(), &Placement::FREE, &samples);
    assert_eq!(thetas.len(), 1);
    assert_close(&thetas[0], &[m, mu], 1e-6);
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).norm() < 1e-12
}

#[test]
fn inertial_rendering_is_eq_4_3() {
    let mut model = submodel("inertial", "()");
    let motion = MasterMotion {
        acceleration: Vec3::new(1.0, 0.0, 0.0),
        ..Default::default()
    };
    let w = model.render(&motion, &Placement::FREE, &[0.35]);
    assert!(
        close(w.force, Vec3::new(0.35, 0.0, 0.35 * 9.81)),
        "{:?}",
        w.force
    );
}

fn table() -> Placement {
    let plane = Plane::horizontal(Vec3::new(0.5, 0.0, 0.04), Vec2::new(0.4, 0.3));
    Placement {
        geometry: Geometry::Plane(plane),
        anchor: plane.origin,
    }
}

#[test]
fn planar_rendering_reproduces_eq_5_2_to_5_5() {
    let mut model = submodel("planar_friction", "(stiffness: 1000.0, damping: 63.2)");
    let (m, mu) = (0.35, 0.23);
    let friction = mu * m * 9.81;
    // Above the plane, inside its bounds, sliding +x and -y (eq. 5.2, 5.3, 5.5 upper case).
    let motion = MasterMotion {
        position: Vec3::new(0.6, 0.1, 0.05),
        velocity: Vec3::new(0.1, -0.05, 0.0),
        acceleration: Vec3::new(0.5, 0.0, 0.0),
        ..Default::default()
    };
    let w = model.render(&motion, &table(), &[m, mu]);
    assert!(
        close(w.force, Vec3::new(m * 0.5 + friction, -friction, m * 9.81)),
        "{:?}",
        w.force
    );
    // Pushed 2 mm into the plane, moving down at 10 mm/s: device force
    // K·0.002 − B·(−0.01) = 2.632 N upward (eq. 5.5), interaction −2.632 N.
    let motion = MasterMotion {
        position: Vec3::new(0.6, 0.1, 0.038),
        velocity: Vec3::new(0.0, 0.0, -0.01),
        ..Default::default()
    };
    let w = model.render(&motion, &table(), &[m, mu]);
    assert!(close(w.force, Vec3::new(0.0, 0.0, -2.632)), "{:?}", w.force);
    // Outside the bounds along x the friction along x vanishes (eq. 5.2 else-case).
    let motion = MasterMotion {
        position: Vec3::new(0.95, 0.1, 0.05),
        velocity: Vec3::new(0.1, 0.1, 0.0),
        ..Default::default()
    };
    let w = model.render(&motion, &table(), &[m, mu]);
    assert!(
        close(w.force, Vec3::new(0.0, friction, m * 9.81)),
        "{:?}",
        w.force
    );
}

#[test]
fn planar_rendering_reproduces_eq_5_4_5_6_5_7() {
    let mut model = submodel(
        "planar_friction",
        "(rotational_stiffness: 2.0, rotational_damping: 0.1, rotational_inertia: 0.01, rotational_friction: 0.05)",
    );
    let motion = MasterMotion {
        position: Vec3::new(0.6, 0.1, 0.05),
        orientation: Vec3::new(0.1, -0.2, 0.0),
        angular_velocity: Vec3::new(0.5, 0.0, 1.0),
        angular_acceleration: Vec3::new(0.0, 0.0, 2.0),
        ..Default::default()
    };
    let w = model.render(&motion, &table(), &[0.35, 0.23]);
    // τx: ω ≠ 0, device K Δθ − B ω with Δθ = −0.1, interaction 2·0.1 + 0.1·0.5.
    // τy: ω = 0, so 0 (eq. 5.6). τz = I ω̇ + e sign(ω) (eq. 5.4).
    assert!(
        close(w.torque, Vec3::new(0.25, 0.0, 0.01 * 2.0 + 0.05)),
        "{:?}",
        w.torque
    );
}

#[test]
fn cavity_rendering_has_walls_floor_and_wall_friction() {
    let mut model = submodel("cavity_friction", "(stiffness: 1000.0, damping: 63.2)");
    let (m, mu) = (0.35, 0.28);
    let cavity = Cavity {
        centre: Vec2::new(0.55, 0.2),
        clearance: Vec2::new(0.001, 0.001),
        top: 0.14,
        floor: 0.11,
        yaw: 0.0,
    };
    let placement = Placement {
        geometry: Geometry::Cavity(cavity),
        anchor: Vec3::new(0.55, 0.2, 0.14),
    };
    // 2 mm into the +x wall, sliding down at 5 cm/s: wall 2 N, friction μ·2 N upward.
    let motion = MasterMotion {
        position: Vec3::new(0.553, 0.2, 0.12),
        velocity: Vec3::new(0.0, 0.0, -0.05),
        ..Default::default()
    };
    let w = model.render(&motion, &placement, &[m, mu]);
    assert!(
        close(w.force, Vec3::new(2.0, 0.0, m * 9.81 - mu * 2.0)),
        "{:?}",
        w.force
    );
    // The −y wall pushes back the other way.
    let motion = MasterMotion {
        position: Vec3::new(0.55, 0.197, 0.12),
        ..Default::default()
    };
    let w = model.render(&motion, &placement, &[m, mu]);
    assert!(
        close(w.force, Vec3::new(0.0, -2.0, m * 9.81)),
        "{:?}",
        w.force
    );
    // 2 mm below the floor, moving down at 1 cm/s: −(K·0.002 + B·0.01).
    let motion = MasterMotion {
        position: Vec3::new(0.55, 0.2, 0.108),
        velocity: Vec3::new(0.0, 0.0, -0.01),
        ..Default::default()
    };
    let w = model.render(&motion, &placement, &[m, mu]);
    assert!(
        close(w.force, Vec3::new(0.0, 0.0, m * 9.81 - 2.632)),
        "{:?}",
        w.force
    );
    // Above the cavity's upper limit nothing constrains: pure inertia.
    let motion = MasterMotion {
        position: Vec3::new(0.6, 0.2, 0.2),
        ..Default::default()
    };
    let w = model.render(&motion, &placement, &[m, mu]);
    assert!(
        close(w.force, Vec3::new(0.0, 0.0, m * 9.81)),
        "{:?}",
        w.force
    );
}

#[test]
fn a_cavity_sample_touching_no_wall_is_uninformative_with_the_mass_known() {
    let mut model = submodel("cavity_friction", "()");
    model.restart(&[0.35, 0.4]);
    let sample = |fx: f64, fy: f64, fz: f64| RemoteSample {
        position: Vec3::new(0.55, 0.2, 0.13),
        velocity: Vec3::new(0.0, 0.0, -0.02),
        wrench: Wrench {
            force: Vec3::new(fx, fy, fz),
            torque: Vec3::zeros(),
        },
        ..Default::default()
    };
    let mut rows = [Regression::default(); 1];
    // A rim grazed on the way in: the z force drops by 0.9 N while the
    // lateral force is the sensor's noise, which read as μ = 2 before.
    model.regress(
        &sample(0.04, -0.04, 0.35 * G - 0.9),
        &Placement::FREE,
        &mut rows,
    );
    assert!(!rows[0].y.is_finite(), "{:?}", rows[0]);
    // A wall pushed with 1.5 N: informative, the load is that wall's.
    model.regress(
        &sample(1.5, 0.04, 0.35 * G + 0.5),
        &Placement::FREE,
        &mut rows,
    );
    assert!(rows[0].y.is_finite(), "{:?}", rows[0]);
    assert!((rows[0].phi[1] + 1.5).abs() < 1e-12, "{:?}", rows[0]);
}

/// The gripper below the sensor is the world's (`world.grasped.gripper_mass`),
/// given to every submodel by the framework: with a 0.4 kg gripper, a
/// lateral stroke's biased reading regresses to the object's mass alone.
#[test]
fn every_built_in_submodel_removes_the_worlds_gripper_not_a_default_one() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("light-gripper");
    std::fs::create_dir_all(&dir).unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let lab = std::fs::read_to_string(format!("{root}/environments/thesis/lab.ron")).unwrap();
    assert!(lab.contains("gripper_mass: 0.7"));
    std::fs::write(
        dir.join("lab.ron"),
        lab.replace("gripper_mass: 0.7", "gripper_mass: 0.4"),
    )
    .unwrap();
    let file = dir.join("light_gripper.ron");
    std::fs::write(
        &file,
        format!(
            "Environment(include: [\"lab.ron\", \"{root}/environments/thesis/protocol.ron\", \"{root}/environments/rigs/sim.ron\", \"{root}/environments/systems/proactive.ron\"])"
        ),
    )
    .unwrap();
    let mut reg = registry();
    let env = mmt_framework::config::loader::load(&file, &mut reg).unwrap();
    let args = env.submodel_args();
    assert_eq!(args.gripper_mass, 0.4);
    let (m, a) = (0.35, 2.0);
    let sample = RemoteSample {
        acceleration: Vec3::new(a, 0.0, 0.0),
        velocity: Vec3::new(0.1, 0.0, 0.0),
        wrench: Wrench {
            // The object's inertia and the 0.4 kg gripper's, no friction.
            force: Vec3::new((m + 0.4) * a, 0.0, 0.0),
            torque: Vec3::zeros(),
        },
        ..Default::default()
    };
    let mut model = reg
        .build::<SubmodelFamily>("inertial", "()", &args)
        .unwrap()
        .into_inner()
        .unwrap();
    let mut rows = [Regression::default(); MAX_CHANNELS];
    model.regress(&sample, &Placement::FREE, &mut rows);
    assert!((rows[0].y - m * a).abs() < 1e-12, "y = {}", rows[0].y);
}
