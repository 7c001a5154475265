//! `mmt sweep` in reduced form (the short scenario): both systems over five
//! delays and three seeds, in parallel; the table, the JSON and the plots
//! are written; bad arguments are refused.

use std::path::Path;
use std::process::Command;

#[test]
fn both_systems_over_five_delays_and_three_seeds() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep");
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "sweep",
            "tests/environments/short_reactive.ron",
            "tests/environments/short_proactive.ron",
            "--delay",
            "0,50,100,250,500",
            "--seeds",
            "3",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2 * 5 * 3);
    assert!(runs.iter().all(|r| r["stopped"].is_null()), "a run stopped");
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 10);
    // Same seeds, same delays: the grid is complete for each system.
    for system in ["short_reactive", "short_proactive"] {
        let delays: Vec<f64> = rows
            .iter()
            .filter(|r| r["system"] == system)
            .map(|r| r["delay_ms"].as_f64().unwrap())
            .collect();
        assert_eq!(delays, [0.0, 50.0, 100.0, 250.0, 500.0]);
    }
    // The proactive system identifies the zones better at every delay.
    for d in [0.0, 50.0, 100.0, 250.0, 500.0] {
        let right = |s: &str| {
            rows.iter()
                .find(|r| r["system"] == s && r["delay_ms"].as_f64() == Some(d))
                .unwrap()["right_percent"]
                .as_f64()
                .unwrap()
        };
        assert!(
            right("short_proactive") > right("short_reactive"),
            "at {d} ms"
        );
    }
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert_eq!(md.lines().filter(|l| l.starts_with("| short_")).count(), 10);
    for f in ["sweep.png", "sweep.svg"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn bad_sweep_arguments_are_refused() {
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_mmt"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(args)
            .output()
            .unwrap()
    };
    let o = run(&[
        "sweep",
        "tests/environments/short_reactive.ron",
        "--delay",
        "5,-5",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("non-negative milliseconds"));
    let o = run(&[
        "sweep",
        "tests/environments/short_reactive.ron",
        "--seeds",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["sweep", "no/such.ron"]);
    assert_eq!(o.status.code(), Some(2));
}

/// `mmt sweep` from the repository's root with `args`, writing to `out`.
fn sweep_into(out: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mmt"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("sweep")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn a_grid_run_in_three_shards_and_merged_equals_the_grid_run_whole() {
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep-shards");
    let _ = std::fs::remove_dir_all(&root);
    let grid = [
        "tests/environments/short_reactive.ron",
        "tests/environments/short_proactive.ron",
        "--delay",
        "0,100",
        "--seeds",
        "2",
    ];
    let whole = root.join("whole");
    let o = sweep_into(&whole, &grid);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut shards = Vec::new();
    for k in 1..=3 {
        let dir = root.join(format!("shard-{k}"));
        let shard = format!("{k}/3");
        let mut args = grid.to_vec();
        args.extend(["--shard", &shard]);
        let o = sweep_into(&dir, &args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let md = std::fs::read_to_string(dir.join("sweep.md")).unwrap();
        assert!(md.contains(&format!("(shard {k}/3: ")), "{md}");
        shards.push(dir);
    }
    let merged = root.join("merged");
    let o = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .arg("sweep")
        .arg("--merge")
        .args(&shards)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The same runs in the same order, the same means: the same files.
    for f in ["sweep.json", "sweep.md"] {
        let read = |d: &Path| std::fs::read_to_string(d.join(f)).unwrap();
        assert_eq!(read(&merged), read(&whole), "{f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(merged.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(json["runs"].as_array().unwrap().len(), 8);
    // A shard missing, or given twice, is refused and named.
    let refused = |dirs: &[&Path]| {
        let o = Command::new(env!("CARGO_BIN_EXE_mmt"))
            .arg("sweep")
            .arg("--merge")
            .args(dirs)
            .arg("--out")
            .arg(root.join("refused"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = refused(&[&shards[0], &shards[2]]);
    assert!(e.contains("shard 2/3 missing"), "{e}");
    let e = refused(&[&shards[0], &shards[0], &shards[1], &shards[2]]);
    assert!(e.contains("shard 1/3 is given twice"), "{e}");
    let e = refused(&[&whole]);
    assert!(e.contains("holds a whole grid, not a shard"), "{e}");
}
