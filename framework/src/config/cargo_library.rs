//! `plugins: ["cargo:<folder>"]`: the shared object that the cargo crate in
//! `<folder>` builds, found wherever cargo put it, so that one environment
//! file works under any `CARGO_TARGET_DIR` and with either profile.
//!
//! The folder is relative to the file that lists it. The library's file
//! name comes from the crate's manifest (`[lib] name`, or the package name
//! with `-` written `_`, as cargo does), and it is looked for in
//! `$CARGO_TARGET_DIR` (when set), in the crate's own `target/` and, for a
//! member of a workspace, in the workspace's `target/`, under `debug/` and
//! `release/` (and their `deps/`, where `cargo test` leaves it); of those
//! that exist, the most recently built is loaded (the one a `cargo build`
//! or `cargo test` just wrote). A target
//! folder set only in `.cargo/config.toml` is not seen: name the file
//! itself then.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// The prefix that marks a plugin entry as a crate folder, not a file.
pub const PREFIX: &str = "cargo:";

/// Why a crate's library was not found: the message, and the command that builds it.
#[derive(Debug)]
pub struct NotFound {
    /// What was looked for, and where.
    pub message: String,
    /// The cargo command that builds the library.
    pub build: String,
}

/// The library file that the crate in `crate_dir` builds, most recent
/// profile first (see the module docs).
pub fn locate(crate_dir: &Path) -> Result<PathBuf, NotFound> {
    let manifest = crate_dir.join("Cargo.toml");
    let build = format!("cargo build --manifest-path {}", manifest.display());
    let text = std::fs::read_to_string(&manifest).map_err(|e| NotFound {
        message: format!(
            "`{PREFIX}` names a plugin crate's folder, and {} cannot be read: {e}",
            manifest.display()
        ),
        build: build.clone(),
    })?;
    let stem = library_name(&text).ok_or_else(|| NotFound {
        message: format!("{} names no package", manifest.display()),
        build: build.clone(),
    })?;
    let file = format!(
        "{}{stem}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let mut targets = Vec::new();
    if let Some(dir) = std::env::var_os("CARGO_TARGET_DIR").filter(|d| !d.is_empty()) {
        targets.push(PathBuf::from(dir));
    }
    targets.push(crate_dir.join("target"));
    targets.extend(workspace_of(crate_dir).map(|w| w.join("target")));
    let candidates: Vec<PathBuf> = targets
        .iter()
        .flat_map(|t| {
            ["debug", "release"].into_iter().flat_map(|p| {
                // `cargo test` builds the library for the tests but leaves it
                // in `deps/`; `cargo build` links it into the profile's folder
                // (same file, same time): on a tie the later one, that, wins.
                [t.join(p).join("deps").join(&file), t.join(p).join(&file)]
            })
        })
        .collect();
    candidates
        .iter()
        .filter_map(|c| Some((modified(c)?, c)))
        .max_by_key(|(t, _)| *t)
        .map(|(_, c)| c.clone())
        .ok_or_else(|| NotFound {
            message: format!(
                "the plugin crate in {} is not built: no {file} in {}",
                crate_dir.display(),
                targets
                    .iter()
                    .map(|t| format!("{0}/debug or {0}/release", t.display()))
                    .collect::<Vec<_>>()
                    .join(", nor in ")
            ),
            build,
        })
}

/// The folder of the workspace `crate_dir` is a member of: the nearest
/// folder above it whose manifest has a `[workspace]` section.
fn workspace_of(crate_dir: &Path) -> Option<PathBuf> {
    let crate_dir = crate_dir.canonicalize().ok()?;
    crate_dir.ancestors().skip(1).find_map(|dir| {
        let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).ok()?;
        let workspace = manifest.lines().any(|l| l.trim() == "[workspace]");
        workspace.then(|| dir.to_path_buf())
    })
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).ok()?.modified().ok()
}

/// The library name cargo gives a manifest's crate: `[lib] name`, or the
/// package's name with `-` as `_`.
fn library_name(manifest: &str) -> Option<String> {
    value_in(manifest, "[lib]", "name")
        .or_else(|| value_in(manifest, "[package]", "name"))
        .map(|n| n.replace('-', "_"))
}

/// A string value `key = "..."` of a manifest section.
pub(crate) fn value_in(manifest: &str, section: &str, key: &str) -> Option<String> {
    let mut inside = false;
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            inside = line == section;
        } else if inside {
            let Some(rest) = line.strip_prefix(key) else {
                continue;
            };
            let Some(value) = rest.trim_start().strip_prefix('=') else {
                continue;
            };
            return Some(value.trim().trim_matches('"').to_string());
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crate_dir(name: &str, manifest: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("mmt-cargo-lib-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("Cargo.toml"), manifest).unwrap();
        dir
    }

    fn touch(path: &Path) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, b"").unwrap();
    }

    #[test]
    fn the_library_is_named_as_cargo_names_it_and_the_latest_profile_wins() {
        let dir = crate_dir(
            "profiles",
            "[package]\nname = \"my-model\"\nversion = \"0.1.0\"\n[lib]\ncrate-type = [\"cdylib\"]\n",
        );
        let file = format!(
            "{}my_model{}",
            std::env::consts::DLL_PREFIX,
            std::env::consts::DLL_SUFFIX
        );
        let e = locate(&dir).unwrap_err();
        assert!(
            e.message.contains("is not built") && e.message.contains(&file),
            "{}",
            e.message
        );
        assert!(
            e.build.starts_with("cargo build --manifest-path "),
            "{}",
            e.build
        );
        touch(&dir.join("target/release").join(&file));
        assert_eq!(
            locate(&dir).unwrap(),
            dir.join("target/release").join(&file)
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
        touch(&dir.join("target/debug").join(&file));
        assert_eq!(locate(&dir).unwrap(), dir.join("target/debug").join(&file));
        // Where `cargo test` leaves it.
        std::thread::sleep(std::time::Duration::from_millis(20));
        touch(&dir.join("target/debug/deps").join(&file));
        assert_eq!(
            locate(&dir).unwrap(),
            dir.join("target/debug/deps").join(&file)
        );
    }

    #[test]
    fn a_workspace_member_is_found_in_the_workspace_target_folder() {
        let ws = crate_dir("workspace", "[workspace]\nmembers = [\"plugins/member\"]\n");
        let member = ws.join("plugins/member");
        std::fs::create_dir_all(&member).unwrap();
        std::fs::write(
            member.join("Cargo.toml"),
            "[package]\nname = \"member\"\n[lib]\ncrate-type = [\"cdylib\"]\n",
        )
        .unwrap();
        let file = format!(
            "{}member{}",
            std::env::consts::DLL_PREFIX,
            std::env::consts::DLL_SUFFIX
        );
        let e = locate(&member).unwrap_err();
        assert!(
            e.message.contains(&ws.join("target").display().to_string()),
            "{}",
            e.message
        );
        // Where `cargo test --workspace` leaves it.
        let built = ws.join("target/debug/deps").join(&file);
        touch(&built);
        assert_eq!(
            locate(&member).unwrap().canonicalize().unwrap(),
            built.canonicalize().unwrap()
        );
    }

    #[test]
    fn a_lib_section_name_wins_over_the_package_name() {
        let manifest = "[package]\nname = \"pkg\"\n\n[lib]\nname = \"custom-lib\"\n";
        assert_eq!(library_name(manifest).as_deref(), Some("custom_lib"));
        assert_eq!(
            library_name("[package]\nname = \"a-b\"\n").as_deref(),
            Some("a_b")
        );
        assert_eq!(library_name("[dependencies]\nname = \"x\"\n"), None);
    }

    #[test]
    fn a_folder_without_a_manifest_says_what_the_prefix_means() {
        let dir = std::env::temp_dir().join(format!("mmt-cargo-lib-none-{}", std::process::id()));
        let e = locate(&dir).unwrap_err();
        assert!(
            e.message.contains("names a plugin crate's folder"),
            "{}",
            e.message
        );
    }
}
