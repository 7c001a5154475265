//! The omega.6 driver's whole FFI path against the DHD stand-in
//! (`plugins/omega6/standin`, built here with cargo): it reads positions and
//! the clutch button, sends forces, never sends more than 12 N or a
//! non-finite value even when the local model asks for more, turns every
//! DHD failure into a message, and releases the device on every exit path.

use libloading::Library;
use mmt_framework::plugin::{HapticArgs, HapticDriver, RigArgs};
use mmt_framework::registry::Configure;
use mmt_framework::runtime::{build, StopCause};
use mmt_framework::signals::{Vec3, Wrench};
use mmt_omega6::{Omega6, Omega6Config};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, OnceLock};

#[repr(C)]
#[derive(Clone, Copy, Debug)]
struct StandinState {
    devices: i32,
    system_type: i32,
    fail_open: i32,
    fail_set_force_at: i32,
    fail_get_position_at: i32,
    position: [f64; 3],
    velocity: [f64; 3],
    orientation: [f64; 3],
    button: i32,
    open: i32,
    closed: i32,
    force_enabled: i32,
    set_force_calls: i32,
    get_position_calls: i32,
    max_force: f64,
    non_finite: i32,
    last_force: [f64; 3],
    watchdog: i32,
    forces_before_watchdog: i32,
}

/// The stand-in, built once, loaded by the test as well as by the driver
/// (the loader hands both the same instance).
struct Standin {
    path: PathBuf,
    lib: Library,
}

static SERIAL: Mutex<()> = Mutex::new(());

fn standin() -> (&'static Standin, MutexGuard<'static, ()>) {
    static BUILT: OnceLock<Standin> = OnceLock::new();
    let guard = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let s = BUILT.get_or_init(|| {
        let target = Path::new(env!("CARGO_TARGET_TMPDIR")).join("dhd-standin");
        let status = std::process::Command::new(env!("CARGO"))
            .args(["build", "--quiet", "-p", "mmt-dhd-standin", "--target-dir"])
            .arg(&target)
            .status()
            .unwrap();
        assert!(status.success(), "building the DHD stand-in failed");
        // Installed under the vendor's name, as the SDK would be.
        let sdk = target.join("sdk");
        std::fs::create_dir_all(&sdk).unwrap();
        let path = sdk.join("libdhd.so.3");
        std::fs::copy(target.join("debug/libmmt_dhd_standin.so"), &path).unwrap();
        // SAFETY: the stand-in's initialisers are Rust statics only.
        let lib = unsafe { Library::new(&path) }.unwrap();
        Standin { path, lib }
    });
    s.reset();
    (s, guard)
}

impl Standin {
    fn reset(&self) {
        // SAFETY: the stand-in's exported signatures.
        unsafe {
            self.lib
                .get::<unsafe extern "C" fn()>(b"standin_reset\0")
                .unwrap()()
        }
    }
    fn get(&self) -> StandinState {
        let mut out = std::mem::MaybeUninit::<StandinState>::uninit();
        unsafe {
            self.lib
                .get::<unsafe extern "C" fn(*mut StandinState)>(b"standin_get\0")
                .unwrap()(out.as_mut_ptr());
            out.assume_init()
        }
    }
    fn set(&self, f: impl FnOnce(&mut StandinState)) {
        let mut s = self.get();
        f(&mut s);
        unsafe {
            self.lib
                .get::<unsafe extern "C" fn(*const StandinState)>(b"standin_set\0")
                .unwrap()(&s)
        }
    }
    fn config(&self) -> Omega6Config {
        Omega6Config {
            library: Some(self.path.clone()),
            ..Default::default()
        }
    }
}

fn args() -> HapticArgs {
    HapticArgs {
        rate_hz: 1000.0,
        seed: 1,
        scaling: 1.0,
        // A real device: no world to play in.
        rig: RigArgs::default(),
    }
}

fn force(x: f64, y: f64, z: f64) -> Wrench {
    Wrench {
        force: Vec3::new(x, y, z),
        torque: Vec3::zeros(),
    }
}

#[test]
fn reads_the_handle_and_the_button_and_never_sends_more_than_12_n_or_nan() {
    let (s, _g) = standin();
    let mut dev = Omega6::configure(s.config(), &args()).unwrap();
    let st = s.get();
    assert_eq!((st.open, st.force_enabled), (1, 1));
    s.set(|st| {
        st.position = [0.01, -0.02, 0.03];
        st.velocity = [0.1, 0.0, -0.1];
        st.button = 1;
    });
    let m = dev.exchange(&force(1.0, 2.0, 3.0)).unwrap();
    assert_eq!(m.position, Vec3::new(0.01, -0.02, 0.03));
    assert_eq!(m.velocity, Vec3::new(0.1, 0.0, -0.1));
    assert!(m.clutch);
    assert_eq!(s.get().last_force, [1.0, 2.0, 3.0]);
    // 100 N asked: 12 N sent, in the same direction.
    dev.exchange(&force(0.0, 60.0, 80.0)).unwrap();
    let st = s.get();
    assert!((st.max_force - 12.0).abs() < 1e-9, "{}", st.max_force);
    assert!((st.last_force[1] / st.last_force[2] - 0.75).abs() < 1e-9);
    // Not finite: zero sent, nothing non-finite ever arrives.
    dev.exchange(&force(f64::NAN, 1.0, 0.0)).unwrap();
    dev.exchange(&force(f64::INFINITY, 0.0, 0.0)).unwrap();
    let st = s.get();
    assert_eq!(st.non_finite, 0);
    assert_eq!(st.last_force, [0.0; 3]);
    assert!(st.max_force <= 12.0 + 1e-9);
    s.set(|st| st.button = 0);
    assert!(!dev.exchange(&Wrench::ZERO).unwrap().clutch);
    // Released on drop: forces zeroed and off, device closed.
    dev.exchange(&force(5.0, 0.0, 0.0)).unwrap();
    drop(dev);
    let st = s.get();
    assert_eq!((st.open, st.closed, st.force_enabled), (0, 1, 0));
    assert_eq!(st.last_force, [0.0; 3]);
}

#[test]
fn yaw_rotates_positions_into_the_world_and_forces_back() {
    let (s, _g) = standin();
    let config = Omega6Config {
        yaw: std::f64::consts::PI,
        ..s.config()
    };
    let mut dev = Omega6::configure(config, &args()).unwrap();
    s.set(|st| st.position = [0.01, 0.02, 0.03]);
    let m = dev.exchange(&force(1.0, 0.0, 2.0)).unwrap();
    assert!((m.position - Vec3::new(-0.01, -0.02, 0.03)).norm() < 1e-12);
    let f = s.get().last_force;
    assert!((f[0] + 1.0).abs() < 1e-12 && f[1].abs() < 1e-12 && f[2] == 2.0);
}

#[test]
fn every_dhd_failure_is_a_clear_error_and_the_device_is_released() {
    let (s, _g) = standin();
    let err = |c: Omega6Config| Omega6::configure(c, &args()).err().unwrap();
    // No such library, and a library that is not the DHD.
    let e = err(Omega6Config {
        library: Some("/nonexistent/libdhd.so".into()),
        ..Default::default()
    });
    assert!(
        e.contains("cannot load the Force Dimension DHD library"),
        "{e}"
    );
    assert!(e.contains("/nonexistent/libdhd.so"), "{e}");
    let e = err(Omega6Config {
        library: Some("libm.so.6".into()),
        ..Default::default()
    });
    assert!(
        e.contains("is not a usable DHD library: it has no `dhdGetDeviceCount`"),
        "{e}"
    );
    // No device.
    s.set(|st| st.devices = 0);
    let e = err(s.config());
    assert!(e.contains("no Force Dimension device is connected"), "{e}");
    // A device that will not open.
    s.reset();
    s.set(|st| st.fail_open = 1);
    let e = err(s.config());
    assert!(
        e.contains("cannot open the Force Dimension device: device busy"),
        "{e}"
    );
    // A device index that is not there.
    s.reset();
    let e = err(Omega6Config {
        device: 3,
        ..s.config()
    });
    assert!(e.contains("device 3 does not exist: 1 device(s)"), "{e}");
    // Another Force Dimension device (a Falcon): refused and closed again.
    s.reset();
    s.set(|st| st.system_type = 60);
    let e = err(s.config());
    assert!(e.contains("DHD system type 60, not an omega.6"), "{e}");
    assert_eq!((s.get().open, s.get().closed), (0, 1));
    // A call failing mid-run: a fault, with the DHD's own text.
    s.reset();
    let mut dev = Omega6::configure(s.config(), &args()).unwrap();
    let calls = s.get().set_force_calls; // configure zeroes the force once
    s.set(|st| st.fail_set_force_at = calls + 3);
    dev.exchange(&Wrench::ZERO).unwrap();
    dev.exchange(&Wrench::ZERO).unwrap();
    let fault = dev.exchange(&Wrench::ZERO).unwrap_err();
    assert_eq!(fault.what, "omega.6: dhdSetForce failed");
    assert_eq!(
        fault.detail(),
        Some("dhdSetForce: the device's power supply is off")
    );
    s.set(|st| {
        st.fail_set_force_at = 0;
        st.fail_get_position_at = st.get_position_calls + 1;
    });
    let fault = dev.exchange(&Wrench::ZERO).unwrap_err();
    assert_eq!(
        fault.detail(),
        Some("dhdGetPosition: communication error between the host and the haptic device")
    );
    drop(dev);
    assert_eq!(s.get().closed, 1);
}

/// The simulated remote side with the omega.6 driver on the local side.
fn environment(s: &Standin, name: &str) -> PathBuf {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(
        &path,
        format!(
            r#"Environment(
    include: [
        "{root}/environments/thesis/lab.ron",
        "{root}/environments/scenarios/touch_table.ron",
        "{root}/environments/systems/proactive.ron",
    ],
    rig: (
        haptic: (kind: "omega6", params: (library: Some({lib:?}))),
        robot: (kind: "sim_franka"),
    ),
    link: (kind: "delay"),
    run: (rate_hz: 1000, seed: 1, scaling: 2.0),
)
"#,
            lib = s.path.display().to_string()
        ),
    )
    .unwrap();
    path
}

#[test]
fn under_the_runtime_the_stand_in_never_receives_more_than_the_limit() {
    let (s, _g) = standin();
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&environment(s, "omega6_standin.ron"), &mut registry)
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let mut run = build(&env, &registry).unwrap();
    let mut largest_rendered: f64 = 0.0;
    for k in 0..3000 {
        // The operator's hand goes down 75 mm in 0.5 s (150 mm at the
        // slave: 30 mm into the table), stays, and comes back up.
        let (z, vz) = match k {
            0..500 => (0.0, 0.0),
            500..1000 => (-0.075 * (k - 500) as f64 / 500.0, -0.15),
            1000..2000 => (-0.075, 0.0),
            _ => (0.0, 0.0),
        };
        s.set(|st| {
            st.position = [0.0, 0.0, z];
            st.velocity = [0.0, 0.0, vz];
        });
        let r = run.step().unwrap();
        largest_rendered = largest_rendered.max(r.rendered.force.norm());
        assert!(r.device.force.norm() <= 12.0 + 1e-9);
    }
    assert!(
        largest_rendered > 12.0,
        "the local model asked for {largest_rendered} N"
    );
    let st = s.get();
    assert!(st.max_force <= 12.0 + 1e-9, "{}", st.max_force);
    assert!(
        st.max_force > 11.9,
        "the limit was reached: {}",
        st.max_force
    );
    assert_eq!(st.non_finite, 0);
    assert_eq!(st.set_force_calls, 3001);
    drop(run);
    assert_eq!(s.get().closed, 1, "released when the run ends");
}

#[test]
fn a_device_failure_mid_run_stops_the_run_with_the_dhd_message() {
    let (s, _g) = standin();
    let mut registry = mmt_all::registry().unwrap();
    let env = mmt_framework::config::load(&environment(s, "omega6_fail.ron"), &mut registry)
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let mut run = build(&env, &registry).unwrap();
    s.set(|st| st.fail_get_position_at = 50);
    let stop = (0..100).find_map(|_| run.step().err()).unwrap();
    assert_eq!(stop.tick, 50);
    let StopCause::Fault(fault) = stop.cause else {
        panic!("{:?}", stop.cause)
    };
    assert_eq!(fault.what, "omega.6: dhdGetPosition failed");
    // The detail the fault carried is the one the stop shows.
    assert_eq!(stop.detail.as_deref(), fault.detail());
    assert_eq!(
        stop.detail.as_deref(),
        Some("dhdGetPosition: communication error between the host and the haptic device")
    );
    assert!(
        stop.plugin.starts_with("haptic driver `omega6`"),
        "{}",
        stop.plugin
    );
    assert!(stop.robot_held.is_some());
    drop(run);
    assert_eq!(s.get().closed, 1);
}

#[test]
fn the_devices_watchdog_is_armed_at_the_first_exchange_not_before() {
    let (s, _g) = standin();
    // Default 20 ms: 160 units of 125 µs, armed right after the first
    // tick's force so that the time before the run does not trip it.
    let mut dev = Omega6::configure(s.config(), &args()).unwrap();
    assert_eq!(s.get().watchdog, 0, "not armed at open");
    dev.exchange(&force(1.0, 0.0, 0.0)).unwrap();
    let st = s.get();
    assert_eq!(st.watchdog, 160);
    assert_eq!(
        st.forces_before_watchdog, 2,
        "the zero at open and the first tick's"
    );
    dev.exchange(&force(1.0, 0.0, 0.0)).unwrap();
    assert_eq!(s.get().forces_before_watchdog, 2, "armed once");
    drop(dev);
    // Unarmed on request.
    s.set(|st| st.watchdog = 0);
    let config = Omega6Config {
        watchdog_s: 0.0,
        ..s.config()
    };
    let mut dev = Omega6::configure(config, &args()).unwrap();
    dev.exchange(&force(1.0, 0.0, 0.0)).unwrap();
    assert_eq!(s.get().watchdog, 0);
    drop(dev);
    // Beyond what a byte of 125 µs holds: refused where it is written.
    let err = ron::from_str::<Omega6Config>("(watchdog_s: 0.05)").unwrap_err();
    assert!(err.to_string().contains("[0, 0.031875] s"), "{err}");
}

#[test]
fn deactivation_zeroes_the_force_and_disarms_the_watchdog_before_the_device_closes() {
    let (s, _g) = standin();
    let mut dev = Omega6::configure(s.config(), &args()).unwrap();
    dev.exchange(&force(3.0, -1.0, 2.0)).unwrap();
    let st = s.get();
    assert_eq!(
        (st.watchdog, st.force_enabled),
        (160, 1),
        "armed, forces on"
    );
    assert_eq!(st.last_force, [3.0, -1.0, 2.0]);
    dev.deactivate().unwrap();
    let st = s.get();
    assert_eq!(st.last_force, [0.0, 0.0, 0.0], "zero force");
    assert_eq!(st.watchdog, 0, "the watchdog disarmed");
    assert_eq!(st.force_enabled, 0, "forces off");
    assert_eq!(
        (st.open, st.closed),
        (1, 0),
        "open until the driver is dropped"
    );
    drop(dev);
    assert_eq!(s.get().closed, 1);

    // A failing device says which call failed.
    let mut dev = Omega6::configure(s.config(), &args()).unwrap();
    dev.exchange(&force(1.0, 0.0, 0.0)).unwrap();
    s.set(|st| st.fail_set_force_at = st.set_force_calls + 1);
    let fault = dev.deactivate().unwrap_err();
    assert!(
        fault.to_string().contains("zeroing the force failed"),
        "{fault}"
    );
    let detail = fault.detail().unwrap_or("");
    assert!(detail.starts_with("dhdSetForce: "), "{detail}");
    assert!(detail.contains("power supply is off"), "{detail}");
}
