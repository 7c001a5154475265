//! Shared-object plugins.
//!
//! A plugin crate built as a `cdylib` calls [`crate::declare_plugin!`] once.
//! That exports two symbols:
//! - `MMT_PLUGIN_DECLARATION`, a `#[repr(C)]` [`PluginDeclaration`] of plain
//!   bytes (magic, plugin ABI version, rustc version, framework version), which
//!   the host reads and checks *before* calling anything in the library;
//! - `mmt_plugin_register`, which hands every factory in the plugin's own
//!   inventory to the host's [`PluginRegistrar`].
//!
//! Factories are Rust values (trait objects, `String`s), so host and plugin
//! must be built by the same rustc against the same framework version; both
//! must use the system allocator (Rust's default). A panic inside the plugin
//! is caught by the plugin's own copy of std (a panic that crossed into the
//! host's copy could not be caught: it would be a foreign exception). The
//! host never unloads a library, since the factories' code lives in it.

use super::{AnyFactory, Registry, Source};
use std::fmt;
use std::path::{Path, PathBuf};

/// Bumped whenever the plugin traits, factories or messages change shape
/// (4: the declaration carries the framework's source fingerprint; 5: a
/// link is two typed ends, `LocalLink` and `RemoteLink`; 6: an estimate
/// report carries its regression row; 7: a policy reports its belief; 8: a
/// policy is told each submodel's channel names; 9: a haptic driver tells
/// its session's length; 10: a cavity has a yaw, a world surface a normal;
/// 11: a fault carries its detail inline, and drivers lose `fault_detail`;
/// a factory answers a typed `PluginError`; 12: a policy sees the map each
/// tick and is told the map's capacity, a report carries a map object;
/// 13: a report names the command its robot executed; 14: the drivers'
/// simulator concerns move to `plugin::rig` (`scripted`, `simulated`,
/// `RigArgs`) and a factory says whether it plays the scenario).
pub const PLUGIN_ABI_VERSION: u32 = 14;

/// First bytes of every declaration.
pub const PLUGIN_MAGIC: [u8; 8] = *b"MMTPLUG\0";

const DECLARATION_SYMBOL: &[u8] = b"MMT_PLUGIN_DECLARATION\0";
const REGISTER_SYMBOL: &[u8] = b"mmt_plugin_register\0";

/// The versioned declaration a shared-object plugin exports. Plain bytes, so
/// that a host can read it whatever compiler built the plugin.
#[repr(C)]
pub struct PluginDeclaration {
    /// [`PLUGIN_MAGIC`].
    pub magic: [u8; 8],
    /// [`PLUGIN_ABI_VERSION`] the plugin was built with.
    pub abi_version: u32,
    /// `rustc --version` of the plugin's compiler, NUL padded.
    pub rustc_version: [u8; 96],
    /// Framework version the plugin was built against, NUL padded.
    pub framework_version: [u8; 32],
    /// [`crate::SOURCE_FINGERPRINT`] of that framework, NUL padded. Read
    /// only once `abi_version` matched: older declarations end before it.
    pub source_fingerprint: [u8; 24],
}

const fn padded<const N: usize>(s: &str) -> [u8; N] {
    let bytes = s.as_bytes();
    let mut out = [0u8; N];
    let mut i = 0;
    while i < bytes.len() && i < N - 1 {
        out[i] = bytes[i];
        i += 1;
    }
    out
}

fn unpadded(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

impl PluginDeclaration {
    /// A declaration with the given versions ([`crate::declare_plugin!`] uses
    /// this host's constants).
    pub const fn new(abi_version: u32, rustc_version: &str, framework_version: &str) -> Self {
        PluginDeclaration {
            magic: PLUGIN_MAGIC,
            abi_version,
            rustc_version: padded(rustc_version),
            framework_version: padded(framework_version),
            source_fingerprint: padded(crate::SOURCE_FINGERPRINT),
        }
    }

    /// The versions, as text.
    pub fn versions(&self) -> Versions {
        Versions {
            abi: self.abi_version,
            rustc: unpadded(&self.rustc_version),
            framework: unpadded(&self.framework_version),
            fingerprint: if self.abi_version == PLUGIN_ABI_VERSION {
                unpadded(&self.source_fingerprint)
            } else {
                // An older declaration ends before the field.
                String::new()
            },
        }
    }
}

/// Plugin ABI, rustc and framework versions.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Versions {
    /// Plugin ABI version.
    pub abi: u32,
    /// `rustc --version`.
    pub rustc: String,
    /// Framework version.
    pub framework: String,
    /// The framework's source fingerprint (empty when the ABI predates it).
    pub fingerprint: String,
}

impl Versions {
    /// This host's versions.
    pub fn host() -> Self {
        PluginDeclaration::new(
            PLUGIN_ABI_VERSION,
            crate::RUSTC_VERSION,
            crate::FRAMEWORK_VERSION,
        )
        .versions()
    }
}

impl fmt::Display for Versions {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "plugin ABI {}, mmt-framework {} (source {}), {}",
            self.abi,
            self.framework,
            if self.fingerprint.is_empty() {
                "-"
            } else {
                &self.fingerprint
            },
            self.rustc
        )
    }
}

/// Why a shared object could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// No file at the path.
    #[error("plugin library {} does not exist", .0.display())]
    Missing(PathBuf),
    /// Something at the path, but not a regular file.
    #[error("plugin library {} is not a regular file (a directory or a device?)", .0.display())]
    NotAFile(PathBuf),
    /// The dynamic loader refused the file.
    #[error("cannot load plugin library {}: {}", .0.display(), .1)]
    Load(PathBuf, String),
    /// The file is a library but not an mmt plugin.
    #[error("{} is not an mmt plugin: {}", .0.display(), .1)]
    NotAPlugin(PathBuf, &'static str),
    /// The plugin was built for another host.
    #[error("plugin library {} was built for {found}, but this host needs {expected}; rebuild the plugin with this host's toolchain and mmt-framework version", path.display())]
    VersionMismatch {
        /// The file.
        path: PathBuf,
        /// What this host needs.
        expected: Box<Versions>,
        /// What the plugin declares.
        found: Box<Versions>,
    },
    /// The plugin's register function failed or panicked.
    #[error("plugin library {} failed to register: {}", .0.display(), .1)]
    Register(PathBuf, String),
    /// The plugin registered a kind that is already registered.
    #[error(transparent)]
    Duplicate(super::DuplicateKind),
}

/// The host side of registration: a plugin hands each of its factories here.
pub trait PluginRegistrar {
    /// Offers one factory.
    fn register(&mut self, factory: AnyFactory);
}

impl PluginRegistrar for Vec<AnyFactory> {
    fn register(&mut self, factory: AnyFactory) {
        self.push(factory);
    }
}

/// The body of a plugin's `mmt_plugin_register`: runs the plugin's `init`,
/// then hands every factory of the plugin's inventory to `registrar`,
/// catching any panic on the plugin's side.
pub fn register_inventory_catching_panics(
    registrar: &mut dyn PluginRegistrar,
    init: fn() -> Result<(), String>,
) -> Result<(), String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        init()?;
        super::for_each_inventory_factory(|f| registrar.register(f));
        Ok(())
    }))
    .unwrap_or_else(|payload| {
        Err(format!(
            "it panicked: {}",
            super::containment::panic_text(payload.as_ref())
        ))
    })
}

/// An `init` that does nothing, for plugins that need none.
pub fn no_init() -> Result<(), String> {
    Ok(())
}

type RegisterFn = fn(&mut dyn PluginRegistrar) -> Result<(), String>;

/// The dynamic loader's own words: libloading's message alone is "dlopen
/// failed", its source says why (not an ELF file, truncated, a missing
/// dependency).
fn loader_reason(e: &libloading::Error) -> String {
    match std::error::Error::source(e) {
        Some(why) => format!("{e}: {why}"),
        None => e.to_string(),
    }
}

/// Reads and checks a declaration against this host's versions.
fn check_declaration(path: &Path, declaration: &PluginDeclaration) -> Result<(), LibraryError> {
    if declaration.magic != PLUGIN_MAGIC {
        return Err(LibraryError::NotAPlugin(
            path.to_path_buf(),
            "its MMT_PLUGIN_DECLARATION does not start with the mmt magic bytes",
        ));
    }
    let found = declaration.versions();
    let expected = Versions::host();
    if found != expected {
        return Err(LibraryError::VersionMismatch {
            path: path.to_path_buf(),
            expected: Box::new(expected),
            found: Box::new(found),
        });
    }
    Ok(())
}

impl Registry {
    /// Loads a shared-object plugin and registers its kinds. Returns how many
    /// kinds it registered. The library is never unloaded.
    pub fn load_library(&mut self, path: &Path) -> Result<usize, LibraryError> {
        match std::fs::metadata(path) {
            Err(_) => return Err(LibraryError::Missing(path.to_path_buf())),
            Ok(m) if !m.is_file() => return Err(LibraryError::NotAFile(path.to_path_buf())),
            Ok(_) => {}
        }
        let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        if self.libraries.contains(&canonical) {
            return Ok(0);
        }
        // SAFETY: loading runs the library's initialisers; an mmt plugin's are
        // inventory's registrations, which only link static nodes.
        let library = unsafe { libloading::Library::new(&canonical) }
            .map_err(|e| LibraryError::Load(canonical.clone(), loader_reason(&e)))?;
        // SAFETY: the symbol, if present, is a `#[repr(C)]` struct of plain
        // bytes, readable whatever built it.
        let declaration: &PluginDeclaration = unsafe {
            let symbol = library
                .get::<*const PluginDeclaration>(DECLARATION_SYMBOL)
                .map_err(|_| {
                    LibraryError::NotAPlugin(
                        canonical.clone(),
                        "it exports no MMT_PLUGIN_DECLARATION (a plugin crate calls `mmt_framework::declare_plugin!();` once at its root and is built with `crate-type = [\"cdylib\"]`)",
                    )
                })?;
            &**symbol
        };
        check_declaration(&canonical, declaration)?;
        // SAFETY: the declaration matched this host's compiler and framework,
        // so the function has the signature `declare_plugin!` gave it.
        let register: RegisterFn = unsafe {
            *library.get::<RegisterFn>(REGISTER_SYMBOL).map_err(|_| {
                LibraryError::NotAPlugin(canonical.clone(), "it exports no mmt_plugin_register")
            })?
        };
        let mut offered: Vec<AnyFactory> = Vec::new();
        register(&mut offered).map_err(|why| LibraryError::Register(canonical.clone(), why))?;
        // Factories point into the library: it must stay loaded for good.
        std::mem::forget(library);
        self.libraries.push(canonical.clone());
        let count = offered.len();
        for any in offered {
            let source = Source::Library {
                path: canonical.clone(),
                origin: any.origin(),
            };
            self.add(any, source).map_err(LibraryError::Duplicate)?;
        }
        Ok(count)
    }
}

/// Exports this crate's plugins from a `cdylib`: call once at the crate root.
/// An optional `init` function runs first when the host loads the library;
/// its error, or a panic in it or in registration, refuses the load with
/// that message.
///
/// ```text
/// mmt_framework::declare_plugin!();
/// mmt_framework::declare_plugin!(init = my_init);   // fn my_init() -> Result<(), String>
/// ```
#[macro_export]
macro_rules! declare_plugin {
    () => {
        $crate::declare_plugin!(init = $crate::registry::no_init);
    };
    (init = $init:path) => {
        $crate::declare_plugin!(@versions
            $crate::registry::PLUGIN_ABI_VERSION,
            $crate::RUSTC_VERSION,
            $crate::FRAMEWORK_VERSION,
            $init);
    };
    (@versions $abi:expr, $rustc:expr, $framework:expr) => {
        $crate::declare_plugin!(@versions $abi, $rustc, $framework, $crate::registry::no_init);
    };
    (@versions $abi:expr, $rustc:expr, $framework:expr, $init:path) => {
        /// The plugin's versioned declaration, checked by the host before anything is called.
        #[no_mangle]
        pub static MMT_PLUGIN_DECLARATION: $crate::registry::PluginDeclaration =
            $crate::registry::PluginDeclaration::new($abi, $rustc, $framework);

        /// Hands this plugin's factories to the host.
        #[no_mangle]
        pub fn mmt_plugin_register(
            registrar: &mut dyn $crate::registry::PluginRegistrar,
        ) -> ::std::result::Result<(), ::std::string::String> {
            $crate::registry::register_inventory_catching_panics(registrar, $init)
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declaration_round_trips_and_mismatch_is_refused() {
        let ok = PluginDeclaration::new(
            PLUGIN_ABI_VERSION,
            crate::RUSTC_VERSION,
            crate::FRAMEWORK_VERSION,
        );
        assert!(check_declaration(Path::new("x.so"), &ok).is_ok());
        let bad = PluginDeclaration::new(PLUGIN_ABI_VERSION + 1, crate::RUSTC_VERSION, "0.0.0");
        let err = check_declaration(Path::new("x.so"), &bad)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("x.so") && err.contains("0.0.0") && err.contains(crate::FRAMEWORK_VERSION),
            "{err}"
        );
    }

    #[test]
    fn a_plugin_built_against_other_framework_code_under_the_same_version_is_refused() {
        let host = PluginDeclaration::new(
            PLUGIN_ABI_VERSION,
            crate::RUSTC_VERSION,
            crate::FRAMEWORK_VERSION,
        );
        assert_eq!(crate::SOURCE_FINGERPRINT.len(), 16);
        assert_eq!(host.versions().fingerprint, crate::SOURCE_FINGERPRINT);
        // Same ABI, compiler and version; other types (a field swapped).
        let other = PluginDeclaration {
            source_fingerprint: padded("0123456789abcdef"),
            ..PluginDeclaration::new(
                PLUGIN_ABI_VERSION,
                crate::RUSTC_VERSION,
                crate::FRAMEWORK_VERSION,
            )
        };
        let err = check_declaration(Path::new("x.so"), &other)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("(source 0123456789abcdef)")
                && err.contains(&format!("(source {})", crate::SOURCE_FINGERPRINT)),
            "{err}"
        );
    }

    #[test]
    fn the_loader_says_why_it_refused_a_file() {
        let dir = std::env::temp_dir().join(format!("mmt-loader-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let junk = dir.join("junk.so");
        std::fs::write(&junk, b"not an ELF file at all").unwrap();
        let mut registry = Registry::default();
        let err = registry.load_library(&junk).unwrap_err().to_string();
        assert!(err.contains("cannot load plugin library"), "{err}");
        assert!(
            err.contains("invalid ELF header") || err.contains("file too short"),
            "the loader's own reason: {err}"
        );
        let err = registry.load_library(&dir).unwrap_err().to_string();
        assert!(err.contains("is not a regular file"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
