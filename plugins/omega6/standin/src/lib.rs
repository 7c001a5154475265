//! A stand-in for Force Dimension's `libdhd.so`, so that the omega.6
//! driver's whole FFI path runs in CI without the device or the SDK.
//!
//! It exports the DHD functions the driver calls with the C signatures of
//! `dhdc.h` (the device id is a trailing `char`, -1 the default device;
//! negative returns are errors whose text `dhdErrorGetLastStr` gives), and
//! simulates one omega.6 (`DHD_DEVICE_OMEGA33`) whose handle pose the test
//! sets. Every force it is sent is recorded: the largest magnitude, whether
//! any was not finite, whether forces were enabled, whether the device was
//! closed. `standin_*` functions let a test configure failures and read the
//! record; a test loads this same file with `dlopen`, which hands back the
//! same instance the driver uses.

#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_double, c_int, c_uchar};
use std::sync::Mutex;

/// `DHD_DEVICE_OMEGA33`: the omega.6 (right-handed).
pub const DHD_DEVICE_OMEGA33: c_int = 34;

/// What the stand-in does and has seen.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct StandinState {
    /// Devices `dhdGetDeviceCount` reports.
    pub devices: c_int,
    /// What `dhdGetSystemType` reports.
    pub system_type: c_int,
    /// Make `dhdOpen`/`dhdOpenID` fail.
    pub fail_open: c_int,
    /// Make `dhdSetForce` fail from this call on (1-based; 0: never).
    pub fail_set_force_at: c_int,
    /// Make `dhdGetPosition` fail from this call on (1-based; 0: never).
    pub fail_get_position_at: c_int,
    /// Handle position, m.
    pub position: [c_double; 3],
    /// Handle velocity, m/s.
    pub velocity: [c_double; 3],
    /// Handle orientation, rad.
    pub orientation: [c_double; 3],
    /// Button 0 state.
    pub button: c_int,
    /// True while the device is open.
    pub open: c_int,
    /// True once the device has been closed after being opened.
    pub closed: c_int,
    /// Force enable state.
    pub force_enabled: c_int,
    /// dhdSetForce calls.
    pub set_force_calls: c_int,
    /// dhdGetPosition calls.
    pub get_position_calls: c_int,
    /// Largest force magnitude received, N.
    pub max_force: c_double,
    /// Non-finite force components received.
    pub non_finite: c_int,
    /// The last force received, N.
    pub last_force: [c_double; 3],
    /// The last `dhdSetWatchdog` value (× 125 µs; 0: never armed).
    pub watchdog: c_int,
    /// `dhdSetForce` calls made before the watchdog was armed.
    pub forces_before_watchdog: c_int,
}

const INITIAL: StandinState = StandinState {
    devices: 1,
    system_type: DHD_DEVICE_OMEGA33,
    fail_open: 0,
    fail_set_force_at: 0,
    fail_get_position_at: 0,
    position: [0.0; 3],
    velocity: [0.0; 3],
    orientation: [0.0; 3],
    button: 0,
    open: 0,
    closed: 0,
    force_enabled: 0,
    set_force_calls: 0,
    get_position_calls: 0,
    max_force: 0.0,
    non_finite: 0,
    last_force: [0.0; 3],
    watchdog: 0,
    forces_before_watchdog: 0,
};

static STATE: Mutex<StandinState> = Mutex::new(INITIAL);
static LAST_ERROR: Mutex<&'static [u8]> = Mutex::new(b"no error\0");

fn state() -> std::sync::MutexGuard<'static, StandinState> {
    STATE.lock().unwrap_or_else(|p| p.into_inner())
}

fn fail(message: &'static [u8]) -> c_int {
    *LAST_ERROR.lock().unwrap_or_else(|p| p.into_inner()) = message;
    -1
}

/// Puts the stand-in back in its initial state (one omega.6, closed).
#[no_mangle]
pub extern "C" fn standin_reset() {
    *state() = INITIAL;
}

/// Replaces the stand-in's state (the test's configuration).
#[no_mangle]
pub unsafe extern "C" fn standin_set(s: *const StandinState) {
    if let Some(s) = s.as_ref() {
        *state() = *s;
    }
}

/// Copies the stand-in's state out.
#[no_mangle]
pub unsafe extern "C" fn standin_get(out: *mut StandinState) {
    if let Some(out) = out.as_mut() {
        *out = *state();
    }
}

#[no_mangle]
pub extern "C" fn dhdGetDeviceCount() -> c_int {
    state().devices
}

#[no_mangle]
pub extern "C" fn dhdOpen() -> c_int {
    dhdOpenID(0)
}

#[no_mangle]
pub extern "C" fn dhdOpenID(id: c_char) -> c_int {
    let mut s = state();
    if s.devices <= 0 || (id as c_int) >= s.devices {
        drop(s);
        return fail(b"no device found\0");
    }
    if s.fail_open != 0 {
        drop(s);
        return fail(b"device busy: another application holds it\0");
    }
    s.open = 1;
    id as c_int
}

fn check_open(id: c_char) -> Result<std::sync::MutexGuard<'static, StandinState>, c_int> {
    let s = state();
    if s.open == 0 || id as c_int >= s.devices.max(1) {
        drop(s);
        return Err(fail(b"invalid device ID\0"));
    }
    Ok(s)
}

#[no_mangle]
pub extern "C" fn dhdGetSystemType(id: c_char) -> c_int {
    match check_open(id) {
        Ok(s) => s.system_type,
        Err(e) => e,
    }
}

#[no_mangle]
pub extern "C" fn dhdSetWatchdog(val: c_uchar, id: c_char) -> c_int {
    match check_open(id) {
        Ok(mut s) => {
            s.watchdog = val as c_int;
            s.forces_before_watchdog = s.set_force_calls;
            0
        }
        Err(e) => e,
    }
}

#[no_mangle]
pub extern "C" fn dhdEnableForce(val: c_uchar, id: c_char) -> c_int {
    match check_open(id) {
        Ok(mut s) => {
            s.force_enabled = (val != 0) as c_int;
            0
        }
        Err(e) => e,
    }
}

#[no_mangle]
pub unsafe extern "C" fn dhdGetPosition(
    px: *mut c_double,
    py: *mut c_double,
    pz: *mut c_double,
    id: c_char,
) -> c_int {
    let mut s = match check_open(id) {
        Ok(s) => s,
        Err(e) => return e,
    };
    s.get_position_calls += 1;
    if s.fail_get_position_at > 0 && s.get_position_calls >= s.fail_get_position_at {
        drop(s);
        return fail(b"communication error between the host and the haptic device\0");
    }
    *px = s.position[0];
    *py = s.position[1];
    *pz = s.position[2];
    0
}

#[no_mangle]
pub unsafe extern "C" fn dhdGetLinearVelocity(
    vx: *mut c_double,
    vy: *mut c_double,
    vz: *mut c_double,
    id: c_char,
) -> c_int {
    let s = match check_open(id) {
        Ok(s) => s,
        Err(e) => return e,
    };
    *vx = s.velocity[0];
    *vy = s.velocity[1];
    *vz = s.velocity[2];
    0
}

#[no_mangle]
pub unsafe extern "C" fn dhdGetOrientationRad(
    oa: *mut c_double,
    ob: *mut c_double,
    og: *mut c_double,
    id: c_char,
) -> c_int {
    let s = match check_open(id) {
        Ok(s) => s,
        Err(e) => return e,
    };
    *oa = s.orientation[0];
    *ob = s.orientation[1];
    *og = s.orientation[2];
    0
}

#[no_mangle]
pub extern "C" fn dhdGetButton(index: c_int, id: c_char) -> c_int {
    match check_open(id) {
        Ok(s) if index == 0 => s.button,
        Ok(_) => 0,
        Err(e) => e,
    }
}

#[no_mangle]
pub extern "C" fn dhdSetForce(fx: c_double, fy: c_double, fz: c_double, id: c_char) -> c_int {
    let mut s = match check_open(id) {
        Ok(s) => s,
        Err(e) => return e,
    };
    s.set_force_calls += 1;
    if s.fail_set_force_at > 0 && s.set_force_calls >= s.fail_set_force_at {
        drop(s);
        return fail(b"the device's power supply is off\0");
    }
    let f = [fx, fy, fz];
    s.non_finite += f.iter().filter(|c| !c.is_finite()).count() as c_int;
    let norm = (fx * fx + fy * fy + fz * fz).sqrt();
    if norm.is_finite() && norm > s.max_force {
        s.max_force = norm;
    }
    s.last_force = f;
    0
}

#[no_mangle]
pub extern "C" fn dhdErrorGetLastStr() -> *const c_char {
    LAST_ERROR
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .as_ptr() as *const c_char
}

#[no_mangle]
pub extern "C" fn dhdClose(id: c_char) -> c_int {
    match check_open(id) {
        Ok(mut s) => {
            s.open = 0;
            s.closed = 1;
            s.force_enabled = 0;
            0
        }
        Err(e) => e,
    }
}
