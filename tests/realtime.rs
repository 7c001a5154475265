//! `mmt run --realtime`: the simulated rig paced by the wall clock at
//! 1 kHz for 10 s, each site on its own thread; the report carries the
//! deadline figures of both threads.

use std::process::Command;
use std::time::Instant;

#[test]
fn ten_seconds_in_real_time_report_their_deadlines() {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("realtime-run");
    let _ = std::fs::remove_dir_all(&out);
    let started = Instant::now();
    let unix_before = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    let o = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .current_dir(root)
        .args([
            "run",
            "environments/thesis/proactive.ron",
            "--realtime",
            "--max-seconds",
            "10",
            "--sched-fifo",
            "10",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let wall = started.elapsed().as_secs_f64();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Paced, not as fast as possible (the lockstep run does 10 s in well under 2).
    assert!(wall >= 9.9, "{wall}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    // One entry per site thread.
    let sites: Vec<&str> = json["deadlines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["site"].as_str().unwrap())
        .collect();
    assert_eq!(sites, ["local", "remote"]);
    for d in json["deadlines"].as_array().unwrap() {
        assert_eq!(d["rate_hz"], 1000.0);
        let ticks = d["ticks"].as_u64().unwrap();
        // The remote thread ends when the local one does, give or take its lag.
        assert!((9_900..=10_000).contains(&ticks), "{ticks}");
        let histogram: Vec<u64> = d["lateness_histogram"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_u64().unwrap())
            .collect();
        assert_eq!(histogram.len(), 6);
        assert_eq!(histogram.iter().sum::<u64>(), ticks);
        assert_eq!(
            d["late"].as_u64().unwrap(),
            histogram[1..].iter().sum::<u64>()
        );
        assert!(d["median_tick_s"].as_f64().unwrap() > 0.0);
        assert!(d["worst_tick_s"].as_f64().unwrap() >= d["median_tick_s"].as_f64().unwrap());
        let notes: Vec<&str> = d["notes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap())
            .collect();
        assert!(
            notes.contains(&"paced by the wall clock at 1000 Hz"),
            "{notes:?}"
        );
        // Granted or refused, the scheduler request is reported, never silent.
        assert!(
            notes
                .iter()
                .any(|n| n.starts_with("SCHED_FIFO priority 10 granted")
                    || n.starts_with("warning: SCHED_FIFO priority 10 was refused")),
            "{notes:?}"
        );
    }
    assert_eq!(json["deadlines"][0]["ticks"], 10_000);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("## Deadlines, local (real time at 1000 Hz)"),
        "{md}"
    );
    assert!(
        md.contains("## Deadlines, remote (real time at 1000 Hz)"),
        "{md}"
    );
    assert!(md.contains("10000 ticks, "), "{md}");
    // Under the wall clock the log's log_time is UNIX time: the run's start
    // plus its time, within the test's own clock; `t` stays the
    // run's time.
    let bytes = std::fs::read(out.join("log.mcap")).unwrap();
    let first = mcap::MessageStream::new(&bytes)
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    let unix_after = unix_before + (wall * 1e9) as u64;
    assert!(
        (unix_before..=unix_after).contains(&first.log_time),
        "{} not within {unix_before}..{unix_after}",
        first.log_time
    );
    let message: serde_json::Value = serde_json::from_slice(&first.data).unwrap();
    // Run time, not UNIX time: the first exchange comes within a second
    // of the start (14 ms once on a loaded machine, so no tighter bound).
    assert!(message["t"].as_f64().unwrap() < 1.0, "{message}");
    let start = json["provenance"]["started_unix_ns"].as_u64().unwrap();
    assert!(first.log_time >= start && first.log_time - start < 1_000_000_000);
}

/// The last `t = X s, N late ticks` of the live line in a terminal's output.
fn last_live_line(output: &str) -> Option<(f64, u64)> {
    let at = output.rfind("real time, t = ")?;
    let rest = &output[at + "real time, t = ".len()..];
    let (t, rest) = rest.split_once(" s, ")?;
    let (late, _) = rest.split_once(" late ticks")?;
    Some((t.parse().ok()?, late.parse().ok()?))
}

#[test]
fn a_real_time_run_in_a_terminal_shows_simulated_time_and_late_ticks_as_it_goes() {
    // A terminal (script(1) gives the run a pseudo-terminal, where the
    // progress line is drawn; in a pipe it is not).
    let root = env!("CARGO_MANIFEST_DIR");
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("realtime-live-line");
    let _ = std::fs::remove_dir_all(&out);
    let command = format!(
        "{} run tests/environments/short_proactive.ron --realtime --max-seconds 3 --out {}",
        env!("CARGO_BIN_EXE_mmt"),
        out.display()
    );
    let o = Command::new("script")
        .current_dir(root)
        .args(["-qfec", &command, "/dev/null"])
        .output()
        .expect("script(1), from util-linux");
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}");
    let (t, late) = last_live_line(&text).unwrap_or_else(|| panic!("no live line in {text}"));
    // It moved with the run, and counts no more late ticks than the report.
    assert!((2.0..=3.0).contains(&t), "{t}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let reported: u64 = report["deadlines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["late"].as_u64().unwrap())
        .sum();
    assert!(late <= reported, "{late} > {reported}");
    assert!(text.contains('%'), "no fraction done in {text}");
}
