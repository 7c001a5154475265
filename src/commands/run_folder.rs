//! Where a command writes its results, and the rule that what an earlier
//! run left there is never replaced without a word: a default folder that
//! holds a result gives way to the next free one (`-2`, `-3`, ...), a folder
//! the user named is refused unless `--overwrite` says to replace it, and
//! then the earlier run's files go first, so that none of them mixes with
//! the new run's.

use super::{io, Failure};
use std::path::{Path, PathBuf};

/// What a run, a comparison, a sweep or a remote site writes, by name.
/// Only these are removed by `--overwrite`; anything else in the folder is
/// the user's and stays.
const WRITTEN: &[&str] = &[
    "report.json",
    "report.md",
    "log.mcap",
    "learned-map.ron",
    "timeline.svg",
    "timeline.png",
    "parameters.svg",
    "parameters.png",
    "forces.svg",
    "forces.png",
    "learned-map.svg",
    "learned-map.png",
    "compare.json",
    "compare.md",
    "sweep.json",
    "sweep.md",
    "sweep.svg",
    "sweep.png",
    "remote.json",
    "remote.md",
];

/// The files of [`WRITTEN`] that `dir` holds: an earlier result when any
/// of them is a report or a log (a folder of figures alone is not a run).
fn earlier_result(dir: &Path) -> Vec<&'static str> {
    let found: Vec<&'static str> = WRITTEN
        .iter()
        .copied()
        .filter(|f| dir.join(f).is_file())
        .collect();
    let is_result = found.iter().any(|f| {
        f.ends_with(".json") || f.ends_with(".md") || *f == "log.mcap" || *f == "learned-map.ron"
    });
    if is_result {
        found
    } else {
        Vec::new()
    }
}

/// The folder to write into: `given` (the user's `--out`) or `default`,
/// created. A given folder that holds an earlier result is an error unless
/// `overwrite`, and then that result's files are removed first; a default
/// folder that holds one is kept and the next free `<default>-N` is used
/// (`overwrite` replaces it instead). Returns the folder and, when it is
/// not the one asked for, a line saying why.
pub(crate) fn claim(
    given: Option<PathBuf>,
    default: PathBuf,
    overwrite: bool,
) -> Result<(PathBuf, Option<String>), Failure> {
    let named = given.is_some();
    let dir = given.unwrap_or(default);
    let earlier = earlier_result(&dir);
    let chosen = if earlier.is_empty() {
        (dir, None)
    } else if overwrite {
        for f in &earlier {
            let path = dir.join(f);
            std::fs::remove_file(&path).map_err(io("remove", &path))?;
        }
        (dir, None)
    } else if named {
        return Err(Failure {
            message: format!(
                "error: {} holds an earlier result ({}); pass --overwrite to replace it, \
                 or --out another folder",
                dir.display(),
                earlier.join(", ")
            ),
            code: 2,
        });
    } else {
        let mut n = 2;
        let next = loop {
            let candidate = with_suffix(&dir, n);
            if earlier_result(&candidate).is_empty() {
                break candidate;
            }
            n += 1;
        };
        let note = format!(
            "{} holds an earlier result, kept; writing to {} (--overwrite replaces it)",
            dir.display(),
            next.display()
        );
        (next, Some(note))
    };
    std::fs::create_dir_all(&chosen.0).map_err(io("create", &chosen.0))?;
    Ok(chosen)
}

/// `dir` with `-n` after its last component.
fn with_suffix(dir: &Path, n: u32) -> PathBuf {
    let mut name = dir.file_name().unwrap_or_default().to_os_string();
    name.push(format!("-{n}"));
    dir.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder() -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "mmt-run-folder-{}-{}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .as_nanos()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn an_empty_or_new_folder_is_used_as_it_is() {
        let root = folder();
        let (dir, note) = claim(None, root.join("run"), false).unwrap();
        assert_eq!(dir, root.join("run"));
        assert!(note.is_none() && dir.is_dir());
        // Figures alone are not a run.
        std::fs::write(dir.join("forces.png"), b"png").unwrap();
        let (again, note) = claim(Some(dir.clone()), root.join("x"), false).unwrap();
        assert_eq!(again, dir);
        assert!(note.is_none());
        std::fs::remove_dir_all(root).unwrap();
    }

    #[test]
    fn a_default_folder_with_a_run_gives_way_to_the_next_free_one() {
        let root = folder();
        let default = root.join("proactive-seed1");
        std::fs::create_dir_all(&default).unwrap();
        std::fs::write(default.join("report.json"), b"{}").unwrap();
        let (dir, note) = claim(None, default.clone(), false).unwrap();
        assert_eq!(dir, root.join("proactive-seed1-2"));
        assert!(note.unwrap().contains("kept"));
        std::fs::write(dir.join("log.mcap"), b"").unwrap();
        let (third, _) = claim(None, default.clone(), false).unwrap();
        assert_eq!(third, root.join("proactive-seed1-3"));
        // The earlier run is untouched.
        assert_eq!(std::fs::read(default.join("report.json")).unwrap(), b"{}");
        std::fs::remove_dir_all(root).unwrap();
    }

    #[test]
    fn a_named_folder_with_a_run_is_refused_and_overwrite_clears_only_what_mmt_wrote() {
        let root = folder();
        let dir = root.join("mine");
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["report.json", "forces.png", "notes.txt"] {
            std::fs::write(dir.join(f), b"old").unwrap();
        }
        let e = claim(Some(dir.clone()), root.join("x"), false).unwrap_err();
        assert_eq!(e.code, 2);
        assert!(
            e.message.contains("--overwrite") && e.message.contains("report.json"),
            "{}",
            e.message
        );
        assert_eq!(std::fs::read(dir.join("report.json")).unwrap(), b"old");
        let (same, note) = claim(Some(dir.clone()), root.join("x"), true).unwrap();
        assert_eq!(same, dir);
        assert!(note.is_none());
        assert!(!dir.join("report.json").exists() && !dir.join("forces.png").exists());
        assert_eq!(std::fs::read(dir.join("notes.txt")).unwrap(), b"old");
        std::fs::remove_dir_all(root).unwrap();
    }
}
