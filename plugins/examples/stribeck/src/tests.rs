use super::*;
use mmt_framework::geometry::{Geometry, Plane};
use mmt_framework::plugin::MAX_PARAMETERS;

fn model(config: StribeckFrictionConfig) -> StribeckFriction {
    StribeckFriction::configure(config, &SubmodelArgs::default()).unwrap()
}

fn table() -> Placement {
    Placement {
        geometry: Geometry::Plane(Plane::horizontal(
            Vec3::new(0.5, 0.0, 0.0),
            Vec2::new(0.4, 0.3),
        )),
        anchor: Vec3::zeros(),
    }
}

/// On the table's surface (object centre 40 mm above it), moving `v` along x.
fn motion(x: f64, v: f64) -> MasterMotion {
    MasterMotion {
        position: Vec3::new(0.5 + x, 0.0, 0.0),
        velocity: Vec3::new(v, 0.0, 0.0),
        ..Default::default()
    }
}

#[test]
fn the_regression_recovers_mass_and_both_friction_levels() {
    let (m, mu_k, mu_s) = (0.35, 0.23, 0.30);
    let mut sm = model(StribeckFrictionConfig::default());
    let placement = table();
    let mut normal = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    // Speeds around the Stribeck velocity, so both levels are excited.
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        let v = 0.01 * (3.0 * t).sin() + 0.0005 * (41.0 * t).cos();
        let a = 0.03 * (3.0 * t).cos();
        let load = 5.0 + 2.0 * (0.7 * t).sin();
        let s = sign_with_deadband(v, sm.c.velocity_deadband);
        let mu = mu_k + (mu_s - mu_k) * sm.stribeck_weight(v);
        let fx = m * a + mu * load * s + sm.gripper_mass * a;
        let sample = RemoteSample {
            t,
            position: Vec3::new(0.5, 0.0, 0.04),
            velocity: Vec3::new(v, 0.0, 0.0),
            acceleration: Vec3::new(a, 0.0, 0.0),
            wrench: Wrench {
                force: Vec3::new(fx, 0.0, -load),
                torque: Vec3::zeros(),
            },
        };
        let mut rows = [Regression::default(); 2];
        sm.regress(&sample, &placement, &mut rows);
        let phi = nalgebra::Vector3::from_column_slice(&rows[0].phi[..3]);
        normal += phi * phi.transpose();
        rhs += phi * rows[0].y;
        assert_eq!(rows[0].phi[3..MAX_PARAMETERS], [0.0; MAX_PARAMETERS - 3]);
    }
    let theta = normal.cholesky().expect("excited").solve(&rhs);
    assert!((theta[0] - m).abs() < 1e-9, "{theta}");
    assert!((theta[1] - mu_k).abs() < 1e-9, "{theta}");
    assert!((theta[2] - mu_s).abs() < 1e-9, "{theta}");
}

#[test]
fn sticking_renders_an_anchor_spring_up_to_breakaway_then_slides_at_the_stribeck_level() {
    let mut sm = model(StribeckFrictionConfig::default());
    let (m, mu_k, mu_s) = (0.35, 0.23, 0.30);
    let theta = [m, mu_k, mu_s];
    let k = sm.c.stick_stiffness;
    let breakaway = mu_s * m * G;
    // At rest the anchor is where the object is: no force.
    let w = sm.render(&motion(0.0, 0.0), &table(), &theta);
    assert!(w.force.x.abs() < 1e-12);
    // Pushed 1 mm without sliding: the spring, in the direction pushed.
    let w = sm.render(&motion(0.001, 0.001), &table(), &theta);
    assert!((w.force.x - k * 0.001).abs() < 1e-9, "{}", w.force.x);
    // 4 mm would need 1.6 N, more than μs m g = 1.03 N: held at breakaway.
    let w = sm.render(&motion(0.004, 0.001), &table(), &theta);
    assert!((w.force.x - breakaway).abs() < 1e-9, "{}", w.force.x);
    // Easing back a little: the dragged anchor now sits 2.58 mm behind.
    let w = sm.render(&motion(0.0035, 0.0), &table(), &theta);
    assert!((w.force.x - (breakaway - k * 0.0005)).abs() < 1e-9);
    // Sliding fast: the kinetic level; just above the dead band: between.
    let w = sm.render(&motion(0.0037, 0.05), &table(), &theta);
    assert!((w.force.x - mu_k * m * G).abs() < 1e-9);
    let w = sm.render(&motion(0.0039, -0.0021), &table(), &theta);
    let mu = mu_k + (mu_s - mu_k) * (-(0.0021f64 / 0.002).powi(2)).exp();
    assert!((w.force.x + mu * m * G).abs() < 1e-9);
    assert!(mu > mu_k && mu < mu_s);
    // Sliding moved the anchor along: stopping there gives no force.
    let w = sm.render(&motion(0.0039, 0.0), &table(), &theta);
    assert!(w.force.x.abs() < 1e-12);
}

#[test]
fn a_jump_between_renderings_starts_a_fresh_anchor_and_off_the_plane_nothing_sticks() {
    let mut sm = model(StribeckFrictionConfig::default());
    let theta = [0.35, 0.23, 0.30];
    sm.render(&motion(0.0, 0.0), &table(), &theta);
    // Rendered again 10 cm away (selected again after some other submodel).
    let w = sm.render(&motion(0.1, 0.0), &table(), &theta);
    assert!(w.force.x.abs() < 1e-12, "{}", w.force.x);
    // Beyond the table's edge (half extent 0.4 m in x) there is no friction.
    sm.render(&motion(0.401, 0.0), &table(), &theta);
    let w = sm.render(&motion(0.403, 0.0), &table(), &theta);
    assert!(w.force.x.abs() < 1e-12);
}

#[test]
fn above_the_plane_the_operator_carries_the_weight_and_below_a_spring_pushes_back() {
    let mut sm = model(StribeckFrictionConfig::default());
    let theta = [0.35, 0.23, 0.30];
    let mut lifted = motion(0.0, 0.0);
    lifted.position.z = 0.05;
    let w = sm.render(&lifted, &table(), &theta);
    assert!((w.force.z - 0.35 * G).abs() < 1e-12);
    let mut pressed = motion(0.0, 0.0);
    pressed.position.z = -0.002;
    let w = sm.render(&pressed, &table(), &theta);
    assert!((w.force.z + 1000.0 * 0.002).abs() < 1e-9, "{}", w.force.z);
}

#[test]
fn a_static_level_below_the_kinetic_one_is_refused() {
    let config = StribeckFrictionConfig {
        mu0: 0.4,
        mu_s0: 0.3,
        ..Default::default()
    };
    let e = StribeckFriction::configure(config, &SubmodelArgs::default()).unwrap_err();
    assert!(e.contains("mu_s0 = 0.3 is below mu0 = 0.4"), "{e}");
}
