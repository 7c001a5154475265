//! `mmt new-plugin NAME --family FAMILY [--dir DIR]`: writes a plugin
//! crate that builds as generated (a shared object depending only on
//! mmt-framework), with its own tests, an environment file that loads it on
//! the simulated rig, and a README. The templates (`templates/<family>/`)
//! are compiled into the binary; the framework and test kit the crate
//! depends on are found at run time ([`find_checkout`]), so that an
//! installed `mmt` works wherever its source is.

use super::Failure;
use std::path::{Path, PathBuf};

/// Options of `mmt new-plugin`.
pub struct NewPluginOptions {
    pub name: String,
    pub family: String,
    pub dir: Option<PathBuf>,
    pub framework: Option<PathBuf>,
}

/// The mmt checkout this binary was built from.
const BUILT_FROM: &str = env!("CARGO_MANIFEST_DIR");

/// Whether `dir` is an mmt checkout a plugin can be generated against:
/// the framework the plugin depends on and the test kit its trial runs on.
fn is_checkout(dir: &Path) -> bool {
    dir.join("framework/Cargo.toml").is_file() && dir.join("testkit/Cargo.toml").is_file()
}

/// The mmt checkout a generated plugin depends on, for a binary that may
/// have been installed (`cargo install --path .`) and its checkout moved:
/// `$MMT_SOURCE`, else the nearest checkout above the current folder, else
/// the checkout this binary was built from if it is still there.
fn find_checkout() -> Result<PathBuf, Failure> {
    if let Some(source) = std::env::var_os("MMT_SOURCE") {
        let source = PathBuf::from(source);
        return if is_checkout(&source) {
            absolute(&source)
        } else {
            Err(invalid(format!(
                "error: MMT_SOURCE is {}, which is not an mmt checkout (no framework/ and testkit/ there)",
                source.display()
            )))
        };
    }
    let here = std::env::current_dir().ok();
    if let Some(found) = here
        .iter()
        .flat_map(|d| d.ancestors())
        .find(|d| is_checkout(d))
    {
        return absolute(found);
    }
    // A test stands in for a checkout that was moved or deleted.
    let built_from = std::env::var_os("MMT_TEST_BUILT_FROM")
        .map_or_else(|| PathBuf::from(BUILT_FROM), PathBuf::from);
    if is_checkout(&built_from) {
        return absolute(&built_from);
    }
    Err(invalid(format!(
        "error: cannot find the mmt source a plugin builds against: this mmt was built from {} ({}), which is no longer there, no folder above this one is an mmt checkout, and MMT_SOURCE is not set.\n  A plugin must be built from the same framework as the mmt that loads it (docs/writing-a-plugin.md §6): set MMT_SOURCE to that checkout (git commit {}), run from inside it, or pass --framework PATH/framework",
        built_from.display(),
        env!("CARGO_PKG_VERSION"),
        env!("MMT_GIT_COMMIT"),
    )))
}

/// The commit of the checkout at `dir`, if git can tell.
fn commit_of(dir: &Path) -> Option<String> {
    let out = std::process::Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
        .filter(|c| !c.is_empty())
}

/// Files every generated crate has (path, template).
const COMMON: &[(&str, &str)] = &[
    (
        "Cargo.toml",
        include_str!("../../templates/common/Cargo.toml.tmpl"),
    ),
    (
        ".gitignore",
        include_str!("../../templates/common/gitignore.tmpl"),
    ),
];

/// The files of one family's template: `src/lib.rs`, its environment file,
/// `tests/trial.rs` and the README.
macro_rules! family {
    ($family:literal) => {
        &[
            (
                "src/lib.rs",
                include_str!(concat!("../../templates/", $family, "/lib.rs.tmpl")),
            ),
            (
                "environments/{{name}}.ron",
                include_str!(concat!("../../templates/", $family, "/env.ron.tmpl")),
            ),
            (
                "tests/trial.rs",
                include_str!(concat!("../../templates/", $family, "/trial.rs.tmpl")),
            ),
            (
                "README.md",
                include_str!(concat!("../../templates/", $family, "/README.md.tmpl")),
            ),
        ]
    };
}

/// The families with a template, and their files. Drivers and links carry
/// the rig's safety and are documented in the guide (§9) instead.
pub const FAMILIES: &[(&str, &[(&str, &str)])] = &[
    ("submodel", family!("submodel")),
    ("estimator", family!("estimator")),
    ("detector", family!("detector")),
    ("policy", family!("policy")),
];

fn invalid(message: String) -> Failure {
    Failure { message, code: 2 }
}

/// A crate name cargo accepts and a kind RON can name: lowercase letters,
/// digits, `_` and `-`, starting with a letter.
fn check_name(name: &str) -> Result<(), Failure> {
    let ok = name.chars().next().is_some_and(|c| c.is_ascii_lowercase())
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == '-');
    if ok {
        Ok(())
    } else {
        Err(invalid(format!(
            "error: `{name}` is not a plugin name: use lowercase letters, digits, `_` or `-`, starting with a letter (e.g. `damped_inertia`)"
        )))
    }
}

/// `damped-inertia` -> `DampedInertia`.
fn type_name(snake: &str) -> String {
    snake
        .split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

fn absolute(p: &Path) -> Result<PathBuf, Failure> {
    p.canonicalize().map_err(|e| {
        invalid(format!(
            "error: {} is not there ({e}); pass --framework PATH to the mmt checkout's framework/ folder",
            p.display()
        ))
    })
}

/// The RON/TOML text of a path (forward slashes, quotes escaped by `{:?}`-free means).
fn text_of(p: &Path) -> String {
    p.display().to_string().replace('\\', "/")
}

pub fn run(o: &NewPluginOptions) -> Result<(), Failure> {
    check_name(&o.name)?;
    let Some((_, files)) = FAMILIES.iter().find(|(f, _)| *f == o.family) else {
        let known: Vec<&str> = FAMILIES.iter().map(|(f, _)| *f).collect();
        return Err(invalid(format!(
            "error: there is no template for the `{}` family (templates: {}); drivers and links are described in docs/writing-a-plugin.md §9, and the built-in crates under plugins/ are worked examples of every family",
            o.family,
            known.join(", ")
        )));
    };
    let framework = match &o.framework {
        Some(f) => absolute(f)?,
        None => find_checkout()?.join("framework"),
    };
    if !framework.join("Cargo.toml").is_file() {
        return Err(invalid(format!(
            "error: {} has no Cargo.toml; pass --framework PATH to the mmt checkout's framework/ folder",
            framework.display()
        )));
    }
    let checkout = framework.parent().unwrap_or(&framework).to_path_buf();
    // The ABI rule: say so when the source found is not the one this mmt
    // was built from (the host would refuse the plugin at load).
    let built = env!("MMT_GIT_COMMIT");
    if let Some(found) = commit_of(&checkout) {
        let same = found.starts_with(built) || built.starts_with(&found);
        if !same && built != "unknown" {
            eprintln!(
                "warning: {} is at commit {found}, and this mmt was built from {built}: build the plugin and the mmt that loads it from the same framework (docs/writing-a-plugin.md §6)",
                checkout.display()
            );
        }
    }
    let environments = checkout.join("environments");
    let dir = o.dir.clone().unwrap_or_else(|| PathBuf::from(&o.name));
    if dir.exists() && dir.read_dir().map_or(true, |mut d| d.next().is_some()) {
        return Err(invalid(format!(
            "error: {} exists and is not empty; choose another --dir",
            dir.display()
        )));
    }
    let crate_name = o.name.replace('-', "_");
    // Paths are written relative to the file that holds them, so that the
    // crate carries no absolute path of the machine it was made on.
    std::fs::create_dir_all(&dir).map_err(|e| Failure {
        message: format!("error: cannot create {}: {e}", dir.display()),
        code: 1,
    })?;
    let root = absolute(&dir)?;
    let from = |base: &Path, to: &Path| {
        let relative = pathdiff::diff_paths(to, base).unwrap_or_else(|| to.to_path_buf());
        text_of(&relative)
    };
    let (framework_rel, testkit_rel) = (
        from(&root, &framework),
        from(&root, &checkout.join("testkit")),
    );
    let environments_rel = from(&root.join("environments"), &environments);
    let fill = |t: &str| {
        t.replace("{{name}}", &o.name)
            .replace("{{crate}}", &crate_name)
            .replace("{{kind}}", &crate_name)
            .replace("{{Type}}", &type_name(&crate_name))
            .replace("{{family}}", &o.family)
            .replace("{{framework}}", &framework_rel)
            .replace("{{environments}}", &environments_rel)
            .replace("{{testkit}}", &testkit_rel)
    };
    let io = |what: &str, p: &Path| {
        let (what, p) = (what.to_string(), p.display().to_string());
        move |e: std::io::Error| Failure {
            message: format!("error: cannot {what} {p}: {e}"),
            code: 1,
        }
    };
    for (path, template) in COMMON.iter().chain(files.iter()) {
        let path = dir.join(fill(path));
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(io("create", parent))?;
        }
        std::fs::write(&path, fill(template)).map_err(io("write", &path))?;
    }
    // The dependency versions this mmt was built with, so that a first build
    // resolves the same ones (cargo drops the entries it does not need).
    let lock = checkout.join("Cargo.lock");
    if lock.is_file() {
        std::fs::copy(&lock, dir.join("Cargo.lock")).map_err(io("copy", &lock))?;
    }
    println!(
        "wrote the {family} plugin `{crate_name}` in {dir}\n\n    cd {dir}\n    cargo test\n    cargo build\n    mmt run environments/{name}.ron\n\nthen edit src/lib.rs; the guide is {guide}",
        family = o.family,
        dir = dir.display(),
        name = o.name,
        guide = checkout.join("docs/writing-a-plugin.md").display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_rust_types_and_bad_names_are_refused() {
        assert_eq!(type_name("damped_inertia"), "DampedInertia");
        assert_eq!(type_name("spring2"), "Spring2");
        assert!(check_name("damped-inertia").is_ok());
        for bad in ["", "Spring", "2spring", "my plugin", "a/b"] {
            assert_eq!(check_name(bad).err().map(|f| f.code), Some(2), "{bad}");
        }
    }
}
