//! `omega6`: the haptic driver for a Force Dimension omega.6 (§6.1), over
//! the vendor's DHD C API, which it loads at run time (so that building mmt
//! needs no SDK).
//!
//! Frames: the DHD reports the handle in its device frame (x towards the
//! operator, y to the right, z up, origin at the workspace centre). `yaw`
//! rotates it about z into the world-aligned frame the teleoperation map
//! expects (design §3); forces go back through the inverse rotation.
//!
//! Safety: every force is checked finite and clamped to `max_force` (at
//! most the omega.6's 12 N) right before `dhdSetForce`, whatever the
//! runtime asked for; a non-finite request becomes zero. On drop (the end of
//! a run, or the containment of a panic) the force is zeroed, forces are
//! disabled and the device is closed.

#![warn(missing_docs)]

mod dhd;

pub use dhd::{Dhd, DEFAULT_NAMES, DHD_DEVICE_OMEGA33, DHD_DEVICE_OMEGA33_LEFT};

use mmt_framework::plugin::{DeviceLimits, Fault, HapticArgs, HapticDriver, MasterState};
use mmt_framework::registry::{Configure, HapticFamily};
use mmt_framework::signals::{Vec3, Wrench};
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};
use std::ffi::{c_char, c_double, c_int};
use std::path::PathBuf;
use std::time::Instant;

/// Config of [`Omega6`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[plugin_config(preflight = check_preflight)]
#[serde(default, deny_unknown_fields)]
pub struct Omega6Config {
    /// libdhd.so to load; None: libdhd.so.3 then libdhd.so on the loader path.
    #[param(unit = "-", range = "path or None")]
    pub library: Option<PathBuf>,
    /// Which device to open (dhdOpenID); -1: the first (dhdOpen).
    #[param(unit = "-", range = "-1 or a device index")]
    pub device: i32,
    /// The button held to clutch (no motion is sent, §6.1).
    ///
    /// The button that works as the clutch (§6.1).
    #[param(unit = "-", range = "[0, 7]")]
    pub clutch_button: i32,
    /// Force limit applied right before dhdSetForce.
    ///
    /// Force limit, N; at most the omega.6's 12 N.
    #[param(unit = "N", range = "(0, 12]")]
    #[serde(deserialize_with = "max_force")]
    pub max_force: f64,
    /// Rotation of the device frame about z into the world-aligned frame.
    #[param(unit = "rad", range = "finite")]
    #[serde(deserialize_with = "check::finite")]
    pub yaw: f64,
    /// The device disables its forces when no command arrives for this long
    /// (dhdSetWatchdog, armed at the first exchange); 0: unarmed.
    ///
    /// The device's own watchdog: it disables its forces when no force
    /// command arrives for this long, so that a process killed outright
    /// (SIGKILL, a crash) does not leave its last force on the hand, s;
    /// 0 leaves it unarmed. Armed at the first exchange, so that the time
    /// between opening the device and the first tick does not trip it.
    #[param(unit = "s", range = "[0, 0.031875]")]
    #[serde(deserialize_with = "watchdog")]
    pub watchdog_s: f64,
}

/// Longest watchdog `dhdSetWatchdog` takes: 255 × 125 µs.
const MAX_WATCHDOG_S: f64 = 255.0 * dhd::WATCHDOG_UNIT_S;

fn watchdog<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if (0.0..=MAX_WATCHDOG_S).contains(&v) {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "{v} is out of range [0, {MAX_WATCHDOG_S}] s: the device's watchdog counts 125 µs in a byte"
        )))
    }
}

fn max_force<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if v > 0.0 && v <= DeviceLimits::OMEGA6.max_force {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "{v} is out of range (0, {}]: the omega.6 renders at most {} N",
            DeviceLimits::OMEGA6.max_force,
            DeviceLimits::OMEGA6.max_force
        )))
    }
}

impl Default for Omega6Config {
    fn default() -> Self {
        Omega6Config {
            library: None,
            device: -1,
            clutch_button: 0,
            max_force: DeviceLimits::OMEGA6.max_force,
            yaw: 0.0,
            watchdog_s: 0.02,
        }
    }
}

impl Omega6Config {
    /// A `library` given by path must be a file there (relative paths are
    /// taken from the working directory, as the run takes them).
    fn check_preflight(&self) -> Result<(), String> {
        match &self.library {
            Some(p) if !p.is_file() => Err(format!(
                "library {} is not a file (install the Force Dimension SDK, or set library: None to search the loader path)",
                p.display()
            )),
            _ => Ok(()),
        }
    }
}

/// An open omega.6.
pub struct Omega6 {
    dhd: Dhd,
    id: c_char,
    limits: DeviceLimits,
    clutch_button: c_int,
    /// cos, sin of `yaw`.
    rotation: (f64, f64),
    started: Instant,
    open: bool,
    /// `dhdSetWatchdog`'s value still to arm at the first exchange.
    watchdog: Option<std::ffi::c_uchar>,
    /// The device's watchdog is armed (to disarm at deactivation).
    armed: bool,
}

fn rotate((c, s): (f64, f64), v: Vec3) -> Vec3 {
    Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

impl Configure<HapticFamily> for Omega6 {
    type Config = Omega6Config;
    fn configure(c: Omega6Config, _: &HapticArgs) -> Result<Self, String> {
        if !(0..=7).contains(&c.clutch_button) {
            return Err(format!(
                "clutch_button {} is out of range [0, 7]",
                c.clutch_button
            ));
        }
        let dhd = Dhd::load(c.library.as_deref())?;
        let at = dhd.path.display().to_string();
        let watchdog = (c.watchdog_s > 0.0).then(|| {
            (c.watchdog_s / dhd::WATCHDOG_UNIT_S)
                .round()
                .clamp(1.0, 255.0) as u8
        });
        if watchdog.is_some() && dhd.set_watchdog.is_none() {
            return Err(format!(
                "{at} has no dhdSetWatchdog (Force Dimension SDK 3.3.2 and later have it), so the device would keep its last force if this process were killed; update the SDK, or set `watchdog_s: 0` to run without the device's watchdog"
            ));
        }
        // SAFETY (every call below): the functions have the dhdc.h signatures
        // and take plain values or pointers to live locals.
        let count = unsafe { (dhd.get_device_count)() };
        if count < 0 {
            return Err(format!(
                "dhdGetDeviceCount failed ({at}): {}",
                dhd.last_error()
            ));
        }
        if count == 0 {
            return Err(format!(
                "no Force Dimension device is connected ({at} found none); check the USB cable, the power supply and the udev rule (docs/guide/real-hardware.md)"
            ));
        }
        let id = if c.device < 0 {
            unsafe { (dhd.open)() }
        } else {
            if c.device >= count || c.device > 127 {
                return Err(format!(
                    "device {} does not exist: {count} device(s) are connected",
                    c.device
                ));
            }
            unsafe { (dhd.open_id)(c.device as c_char) }
        };
        if id < 0 {
            return Err(format!(
                "cannot open the Force Dimension device: {}",
                dhd.last_error()
            ));
        }
        let driver = Omega6 {
            id: id as c_char,
            limits: DeviceLimits {
                max_force: c.max_force,
                ..DeviceLimits::OMEGA6
            },
            clutch_button: c.clutch_button,
            rotation: (c.yaw.cos(), c.yaw.sin()),
            started: Instant::now(),
            open: true,
            watchdog,
            armed: false,
            dhd,
        };
        // From here on, an error drops the driver, which closes the device.
        let kind = unsafe { (driver.dhd.get_system_type)(driver.id) };
        if kind < 0 {
            return Err(format!(
                "dhdGetSystemType failed: {}",
                driver.dhd.last_error()
            ));
        }
        if kind != DHD_DEVICE_OMEGA33 && kind != DHD_DEVICE_OMEGA33_LEFT {
            return Err(format!(
                "the connected device is DHD system type {kind}, not an omega.6 ({DHD_DEVICE_OMEGA33} or {DHD_DEVICE_OMEGA33_LEFT}); its force limit and workspace differ, so this driver refuses it"
            ));
        }
        if unsafe { (driver.dhd.set_force)(0.0, 0.0, 0.0, driver.id) } < 0
            || unsafe { (driver.dhd.enable_force)(dhd::DHD_ON, driver.id) } < 0
        {
            return Err(format!(
                "cannot enable forces on the omega.6: {}",
                driver.dhd.last_error()
            ));
        }
        Ok(driver)
    }
}

impl Omega6 {
    /// The fault of a failed `call`, with the DHD's error text as its detail.
    fn failed(&self, call: &'static str, what: &'static str) -> Fault {
        Fault::device(what)
            .with_detail(call)
            .with_detail(": ")
            .with_detail(self.dhd.last_error())
    }

    fn read(&self, f: dhd::GetVector) -> Result<Vec3, ()> {
        let (mut x, mut y, mut z): (c_double, c_double, c_double) = (0.0, 0.0, 0.0);
        // SAFETY: pointers to live locals, dhdc.h signature.
        let r = unsafe { f(&mut x, &mut y, &mut z, self.id) };
        if r < 0 {
            Err(())
        } else {
            Ok(Vec3::new(x, y, z))
        }
    }
}

impl HapticDriver for Omega6 {
    fn limits(&self) -> DeviceLimits {
        self.limits
    }

    fn exchange(&mut self, device_force: &Wrench) -> Result<MasterState, Fault> {
        // Clamped (and non-finite made zero) here, not only upstream.
        let safe = self.limits.clamp(device_force);
        let f = rotate((self.rotation.0, -self.rotation.1), safe.force);
        // SAFETY: dhdc.h signature, plain values.
        if unsafe { (self.dhd.set_force)(f.x, f.y, f.z, self.id) } < 0 {
            return Err(self.failed("dhdSetForce", "omega.6: dhdSetForce failed"));
        }
        if let (Some(val), Some(arm)) = (self.watchdog, self.dhd.set_watchdog) {
            // SAFETY: dhdc.h signature, plain values.
            if unsafe { arm(val, self.id) } < 0 {
                return Err(self.failed("dhdSetWatchdog", "omega.6: dhdSetWatchdog failed"));
            }
            self.watchdog = None;
            self.armed = true;
        }
        let position = self
            .read(self.dhd.get_position)
            .map_err(|_| self.failed("dhdGetPosition", "omega.6: dhdGetPosition failed"))?;
        let velocity = self.read(self.dhd.get_linear_velocity).map_err(|_| {
            self.failed(
                "dhdGetLinearVelocity",
                "omega.6: dhdGetLinearVelocity failed",
            )
        })?;
        let orientation = self.read(self.dhd.get_orientation_rad).map_err(|_| {
            self.failed(
                "dhdGetOrientationRad",
                "omega.6: dhdGetOrientationRad failed",
            )
        })?;
        // SAFETY: dhdc.h signature, plain values.
        let button = unsafe { (self.dhd.get_button)(self.clutch_button, self.id) };
        if button < 0 {
            return Err(self.failed("dhdGetButton", "omega.6: dhdGetButton failed"));
        }
        Ok(MasterState {
            t: self.started.elapsed().as_secs_f64(),
            position: rotate(self.rotation, position),
            velocity: rotate(self.rotation, velocity),
            // Small-angle: the DHD's Euler angles taken as a rotation vector.
            orientation: rotate(self.rotation, orientation),
            clutch: button != 0,
        })
    }

    fn deactivate(&mut self) -> Result<(), Fault> {
        self.release()
    }
}

impl Omega6 {
    /// Zero force, the watchdog disarmed (so that the device does not trip
    /// it between runs), forces disabled; the device stays open until the
    /// driver is dropped.
    fn release(&mut self) -> Result<(), Fault> {
        // SAFETY (each call): dhdc.h signatures, plain values; the device is open.
        if unsafe { (self.dhd.set_force)(0.0, 0.0, 0.0, self.id) } < 0 {
            return Err(self.failed("dhdSetForce", "omega.6: zeroing the force failed"));
        }
        if let (true, Some(arm)) = (self.armed, self.dhd.set_watchdog) {
            // 0 disables the device's watchdog (dhdc.h).
            if unsafe { arm(0, self.id) } < 0 {
                return Err(self.failed("dhdSetWatchdog", "omega.6: disarming the watchdog failed"));
            }
            self.armed = false;
        }
        if unsafe { (self.dhd.enable_force)(dhd::DHD_OFF, self.id) } < 0 {
            return Err(self.failed("dhdEnableForce", "omega.6: disabling forces failed"));
        }
        Ok(())
    }
}

impl Drop for Omega6 {
    fn drop(&mut self) {
        if self.open {
            // SAFETY: dhdc.h signatures; the device is open.
            unsafe {
                (self.dhd.set_force)(0.0, 0.0, 0.0, self.id);
                (self.dhd.enable_force)(dhd::DHD_OFF, self.id);
                (self.dhd.close)(self.id);
            }
            self.open = false;
        }
    }
}

mmt_framework::register_plugin!(
    HapticFamily,
    "omega6",
    Omega6,
    "Force Dimension omega.6 over the DHD C API (libdhd.so loaded at run time), forces clamped to 12 N, §6.1"
);

/// Forces this crate to be linked (see `mmt-all`).
pub fn link() {}
