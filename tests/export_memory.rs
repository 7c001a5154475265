//! `mmt export` streams the log: its peak memory does not grow
//! with the log's length (a 600 s log needed 7.3 GB when it was read whole).
//!
//! A binary of its own: a child's peak memory as `wait4` reports it
//! includes the spawning process's at the moment of the spawn (Linux takes
//! the old address space's high-water mark at `exec`), so the exporter must
//! be spawned from a small process, not from the suite while its other
//! tests hold whole runs in memory (368 MB measured that way).

use std::path::{Path, PathBuf};
use std::process::Command;

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("export-memory")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A run of the thesis world held still for `seconds`; its log.
fn log_of(seconds: f64) -> PathBuf {
    let d = dir(&format!("hold-{seconds}"));
    let root = env!("CARGO_MANIFEST_DIR");
    let env = d.join("hold.ron");
    std::fs::write(
        &env,
        format!(
            "Environment(include: [\"{root}/environments/thesis/reactive.ron\"], scenario: (start: (0.35, -0.15, 0.44), steps: [Hold(duration: {seconds})]))"
        ),
    )
    .unwrap();
    let out = d.join("run");
    let run = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .arg("run")
        .arg(&env)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    out.join("log.mcap")
}

/// Exports `log`; the exporter's peak resident memory, bytes.
// The child is reaped by wait4, which also reports its own peak memory.
#[allow(clippy::zombie_processes)]
fn export_peak(log: &Path) -> u64 {
    let csv = log.with_file_name("csv");
    let child = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .arg("export")
        .arg(log)
        .arg("--csv")
        .arg(&csv)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value to be written into.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: waits for our own child, with valid pointers.
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as i32);
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "{status}"
    );
    assert!(csv.join("master.csv").exists());
    // The 3D view's drawings are not tables.
    assert!(!csv.join("foxglove_scene.csv").exists());
    // Linux reports ru_maxrss in KiB.
    usage.ru_maxrss as u64 * 1024
}

#[test]
fn the_exporters_memory_does_not_grow_with_the_logs_length() {
    let (short, long) = (log_of(2.0), log_of(20.0));
    let (short_size, long_size) = (
        std::fs::metadata(&short).unwrap().len(),
        std::fs::metadata(&long).unwrap().len(),
    );
    let (short_peak, long_peak) = (export_peak(&short), export_peak(&long));
    eprintln!(
        "export peak: {:.1} MB for a {:.1} MB log, {:.1} MB for a {:.1} MB log",
        short_peak as f64 / 1e6,
        short_size as f64 / 1e6,
        long_peak as f64 / 1e6,
        long_size as f64 / 1e6
    );
    assert!(long_size > 8 * short_size / 2, "{short_size} {long_size}");
    // Ten times the log, the same memory (within allocator noise).
    assert!(
        long_peak < short_peak + short_peak / 2 + (4 << 20),
        "{short_peak} -> {long_peak}"
    );
    assert!(long_peak < 200 << 20, "{long_peak}");
}
