//! What to run when a plugin library an environment lists is missing:
//! the cargo command that builds it, with the package's real name (cargo
//! turns `my-model` into `libmy_model.so`, so the file alone does not say
//! which) and the profile its folder names (`target/debug`, `target/release`
//! or a custom profile).

use std::path::Path;

/// The command that builds the library at `path`, if `path` is a cargo
/// library's file name (`lib<name>.so`).
pub fn build_command(path: &Path) -> Option<String> {
    let file = path.file_name()?.to_str()?;
    let stem = file.strip_prefix("lib")?.strip_suffix(".so")?;
    if stem.is_empty() {
        return None;
    }
    let profile_dir = path.parent();
    let profile = profile_dir
        .and_then(|d| d.file_name())
        .and_then(|n| n.to_str())
        .unwrap_or("release");
    let flag = match profile {
        "debug" => String::new(),
        "release" => " --release".to_string(),
        // `target/<profile>` for a custom profile; elsewhere we cannot tell.
        p if profile_dir
            .and_then(Path::parent)
            .and_then(Path::file_name)
            .is_some_and(|t| t == "target") =>
        {
            format!(" --profile {p}")
        }
        _ => " --release".to_string(),
    };
    // The folder that holds `target/`, when the library is in one.
    let root = profile_dir
        .and_then(Path::parent)
        .filter(|t| t.file_name().is_some_and(|n| n == "target"))
        .and_then(Path::parent);
    Some(match root.and_then(|r| package_named(r, stem)) {
        Some(package) => format!("cargo build{flag} -p {package}"),
        None => format!(
            "`cargo build{flag} -p PACKAGE`, where PACKAGE is the package whose library is `{stem}` (cargo writes a `-` in a package's name as `_` in its library's)"
        ),
    })
}

/// The package under `root` (its own manifest, or one or two folders down)
/// whose library file is `lib<stem>.so`.
fn package_named(root: &Path, stem: &str) -> Option<String> {
    let mut manifests = vec![root.join("Cargo.toml")];
    for dir in subdirs(root) {
        manifests.push(dir.join("Cargo.toml"));
        manifests.extend(subdirs(&dir).into_iter().map(|d| d.join("Cargo.toml")));
    }
    manifests.iter().find_map(|m| {
        let name =
            super::cargo_library::value_in(&std::fs::read_to_string(m).ok()?, "[package]", "name")?;
        (name.replace('-', "_") == stem).then_some(name)
    })
}

fn subdirs(dir: &Path) -> Vec<std::path::PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir() && !p.ends_with("target") && !p.ends_with(".git"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crate_in(name: &str, package: &str) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("mmt-build-hint-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("src")).unwrap();
        std::fs::write(
            dir.join("Cargo.toml"),
            format!("[package]\nname = \"{package}\"\nversion = \"0.1.0\"\n\n[lib]\ncrate-type = [\"cdylib\"]\n"),
        )
        .unwrap();
        dir
    }

    #[test]
    fn the_package_is_named_as_its_manifest_names_it_and_the_profile_as_its_folder() {
        let under = crate_in("under", "my_model");
        assert_eq!(
            build_command(&under.join("target/debug/libmy_model.so")).unwrap(),
            "cargo build -p my_model"
        );
        let hyphen = crate_in("hyphen", "my-model");
        assert_eq!(
            build_command(&hyphen.join("target/release/libmy_model.so")).unwrap(),
            "cargo build --release -p my-model"
        );
        assert_eq!(
            build_command(&hyphen.join("target/fast-tests/libmy_model.so")).unwrap(),
            "cargo build --profile fast-tests -p my-model"
        );
    }

    #[test]
    fn a_package_in_a_workspace_member_is_found() {
        let ws = crate_in("workspace", "the-workspace");
        std::fs::create_dir_all(ws.join("plugins/friction")).unwrap();
        std::fs::write(
            ws.join("plugins/friction/Cargo.toml"),
            "[package]\nname = \"mmt-friction\"\n",
        )
        .unwrap();
        assert_eq!(
            build_command(&ws.join("target/release/libmmt_friction.so")).unwrap(),
            "cargo build --release -p mmt-friction"
        );
    }

    #[test]
    fn without_a_manifest_it_says_what_it_cannot_tell() {
        let hint = build_command(Path::new("/nowhere/plugins/libmmt_nothing.so")).unwrap();
        assert!(
            hint.contains("-p PACKAGE") && hint.contains("library is `mmt_nothing`"),
            "{hint}"
        );
        assert!(build_command(Path::new("model.dll")).is_none());
    }
}
