//! The Force Dimension DHD C API, resolved at run time from `libdhd.so`.
//!
//! Signatures follow `dhdc.h`: every device function takes the device id as
//! a trailing `char` (-1: the default device) and returns a negative value
//! on error, whose text `dhdErrorGetLastStr` gives.

use libloading::Library;
use std::ffi::{c_char, c_double, c_int, c_uchar, CStr};
use std::path::{Path, PathBuf};

/// `DHD_DEVICE_OMEGA33`: the omega.6.
pub const DHD_DEVICE_OMEGA33: c_int = 34;
/// `DHD_DEVICE_OMEGA33_LEFT`: the left-handed omega.6.
pub const DHD_DEVICE_OMEGA33_LEFT: c_int = 36;
/// `DHD_ON`.
pub const DHD_ON: c_uchar = 1;
/// `DHD_OFF`.
pub const DHD_OFF: c_uchar = 0;

/// Names tried on the loader path when no library is configured.
pub const DEFAULT_NAMES: [&str; 2] = ["libdhd.so.3", "libdhd.so"];

type GetDeviceCount = unsafe extern "C" fn() -> c_int;
type Open = unsafe extern "C" fn() -> c_int;
type OpenId = unsafe extern "C" fn(c_char) -> c_int;
type GetSystemType = unsafe extern "C" fn(c_char) -> c_int;
type EnableForce = unsafe extern "C" fn(c_uchar, c_char) -> c_int;
/// `dhdGetPosition`, `dhdGetLinearVelocity`, `dhdGetOrientationRad`.
pub type GetVector =
    unsafe extern "C" fn(*mut c_double, *mut c_double, *mut c_double, c_char) -> c_int;
type GetButton = unsafe extern "C" fn(c_int, c_char) -> c_int;
type SetForce = unsafe extern "C" fn(c_double, c_double, c_double, c_char) -> c_int;
type ErrorGetLastStr = unsafe extern "C" fn() -> *const c_char;
type Close = unsafe extern "C" fn(c_char) -> c_int;
/// `dhdSetWatchdog`.
pub type SetWatchdog = unsafe extern "C" fn(c_uchar, c_char) -> c_int;

/// The unit of `dhdSetWatchdog`'s duration, s.
pub const WATCHDOG_UNIT_S: f64 = 125e-6;

/// The resolved functions. The library stays loaded while this lives.
pub struct Dhd {
    /// `int dhdGetDeviceCount(void)`.
    pub get_device_count: GetDeviceCount,
    /// `int dhdOpen(void)`: opens the first device, returns its id.
    pub open: Open,
    /// `int dhdOpenID(char ID)`.
    pub open_id: OpenId,
    /// `int dhdGetSystemType(char ID)`: a `DHD_DEVICE_*` value.
    pub get_system_type: GetSystemType,
    /// `int dhdEnableForce(uchar val, char ID)`.
    pub enable_force: EnableForce,
    /// `int dhdGetPosition(double *px, double *py, double *pz, char ID)`, m.
    pub get_position: GetVector,
    /// `int dhdGetLinearVelocity(double *vx, double *vy, double *vz, char ID)`, m/s.
    pub get_linear_velocity: GetVector,
    /// `int dhdGetOrientationRad(double *oa, double *ob, double *og, char ID)`, rad.
    pub get_orientation_rad: GetVector,
    /// `int dhdGetButton(int index, char ID)`: `DHD_ON` or `DHD_OFF`.
    pub get_button: GetButton,
    /// `int dhdSetForce(double fx, double fy, double fz, char ID)`, N.
    pub set_force: SetForce,
    /// `const char* dhdErrorGetLastStr(void)`.
    pub error_get_last_str: ErrorGetLastStr,
    /// `int dhdClose(char ID)`.
    pub close: Close,
    /// `int dhdSetWatchdog(uchar val, char ID)`: the device disables its
    /// forces when no force command arrives for `val` × 125 µs (SDK 3.3.2
    /// and later; `None` in older libraries).
    pub set_watchdog: Option<SetWatchdog>,
    /// Where it was loaded from.
    pub path: PathBuf,
    _library: Library,
}

/// An error with its cause (libloading keeps the loader's text there).
fn with_source(e: &dyn std::error::Error) -> String {
    match e.source() {
        Some(s) => format!("{e}: {s}"),
        None => e.to_string(),
    }
}

impl Dhd {
    /// Loads `library`, or the first of [`DEFAULT_NAMES`] the loader finds.
    pub fn load(library: Option<&Path>) -> Result<Dhd, String> {
        let candidates: Vec<PathBuf> = match library {
            Some(p) => vec![p.to_path_buf()],
            None => DEFAULT_NAMES.iter().map(PathBuf::from).collect(),
        };
        let mut tried = Vec::new();
        for path in candidates {
            // SAFETY: loading runs the library's initialisers; the DHD SDK's
            // (or the stand-in's) have no preconditions.
            match unsafe { Library::new(&path) } {
                Ok(lib) => return Self::resolve(lib, path),
                Err(e) => tried.push(format!("{}: {}", path.display(), with_source(&e))),
            }
        }
        Err(format!(
            "cannot load the Force Dimension DHD library ({}); install the Force Dimension SDK so that the loader finds libdhd.so.3, or set `library: \"/path/to/libdhd.so\"` in the driver's params",
            tried.join("; ")
        ))
    }

    fn resolve(lib: Library, path: PathBuf) -> Result<Dhd, String> {
        macro_rules! sym {
            ($name:literal, $ty:ty) => {
                // SAFETY: the symbol has the `dhdc.h` signature `$ty`.
                *unsafe { lib.get::<$ty>(concat!($name, "\0").as_bytes()) }.map_err(|e| {
                    format!(
                        "{} is not a usable DHD library: it has no `{}` ({})",
                        path.display(),
                        $name,
                        with_source(&e)
                    )
                })?
            };
        }
        Ok(Dhd {
            get_device_count: sym!("dhdGetDeviceCount", GetDeviceCount),
            open: sym!("dhdOpen", Open),
            open_id: sym!("dhdOpenID", OpenId),
            get_system_type: sym!("dhdGetSystemType", GetSystemType),
            enable_force: sym!("dhdEnableForce", EnableForce),
            get_position: sym!("dhdGetPosition", GetVector),
            get_linear_velocity: sym!("dhdGetLinearVelocity", GetVector),
            get_orientation_rad: sym!("dhdGetOrientationRad", GetVector),
            get_button: sym!("dhdGetButton", GetButton),
            set_force: sym!("dhdSetForce", SetForce),
            error_get_last_str: sym!("dhdErrorGetLastStr", ErrorGetLastStr),
            close: sym!("dhdClose", Close),
            // SAFETY: the symbol, where it exists, has the dhdc.h signature.
            set_watchdog: unsafe { lib.get::<SetWatchdog>(b"dhdSetWatchdog\0") }
                .ok()
                .map(|f| *f),
            path,
            _library: lib,
        })
    }

    /// The text of the last DHD error (no allocation: the SDK's own static
    /// string).
    pub fn last_error(&self) -> &'static str {
        // SAFETY: dhdErrorGetLastStr returns a NUL-terminated static string
        // (or null).
        let ptr = unsafe { (self.error_get_last_str)() };
        if ptr.is_null() {
            return "unknown error";
        }
        unsafe { CStr::from_ptr(ptr) }
            .to_str()
            .unwrap_or("an error text that is not UTF-8")
    }
}
