//! A real-time run whose log writer is starved: the run goes
//! on, and the report says what was not logged and which zones it touches,
//! instead of silently reporting fewer zones.

use std::path::Path;
use std::process::Command;

#[test]
fn a_starved_writer_loses_records_and_the_report_says_which() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("starved-writer");
    let _ = std::fs::remove_dir_all(&out);
    // The writer stalls 5.5 s: its queue (4096 records) is full after about
    // 4.1 s, and the next 1.4 s of records find no room.
    let run = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("MMT_TEST_WRITER_STALL_MS", "5500")
        .args([
            "run",
            "tests/environments/short_proactive.ron",
            "--realtime",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let ticks = report["ticks"].as_u64().unwrap();
    let dropped = report["dropped"]["ticks"].as_u64().unwrap();
    let gaps = report["dropped"]["gaps"].as_array().unwrap();
    eprintln!(
        "{ticks} records kept, {dropped} dropped in {} gaps",
        gaps.len()
    );
    assert!(dropped > 500, "{dropped}");
    // Kept and dropped make the whole run (7.8 s at 1 kHz).
    assert!(
        (7000..8500).contains(&(ticks + dropped)),
        "{ticks} + {dropped}"
    );
    assert!(!gaps.is_empty());
    for g in gaps {
        assert!(
            g["from"].as_f64().unwrap() <= g["to"].as_f64().unwrap(),
            "{g}"
        );
        assert!(!g["zones"].as_array().unwrap().is_empty(), "{g}");
    }
    let zones = report["zones"].as_array().unwrap();
    assert!(
        zones
            .iter()
            .any(|z| z["dropped_ticks"].as_u64().unwrap_or(0) > 0),
        "{zones:?}"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains(&format!("**{dropped} tick records were not logged")),
        "{md}"
    );
    assert!(md.contains("records not logged)"), "{md}");
}
