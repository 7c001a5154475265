//! The report as Markdown tables.

use super::RunReport;
use std::fmt::Write;

fn opt(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{:.*}", digits, v * scale))
}

/// A table's header row of `columns` and its separator row.
fn header(s: &mut String, columns: &[&str]) {
    let _ = writeln!(s, "| {} |", columns.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(columns.len()));
}

/// `report.md`: the switch timeline, C_t, NRMSE and truth scores per zone.
pub fn to_markdown(r: &RunReport) -> String {
    let mut s = String::new();
    let recording = (r.provenance.as_ref()).and_then(|p| p.recording.as_ref());
    match recording {
        Some(rec) => {
            let _ = writeln!(s, "# mmt replay: {} through {}\n", rec.path, r.environment);
            let _ = writeln!(
                s,
                "A replay, open loop: the {} recorded ticks of `{}` (SHA-256 {}) fed through this system; what it rendered and commanded went nowhere.\n",
                rec.ticks, rec.path, rec.sha256
            );
        }
        None => {
            let _ = writeln!(s, "# mmt run: {}\n", r.environment);
        }
    }
    if let Some(stop) = &r.stop {
        let _ = writeln!(
            s,
            "**The run ended in its safe state at tick {} (t = {:.3} s): {}.** Everything below covers the run up to then.\n",
            stop.tick,
            stop.t,
            stop.message.replace('\n', "; ")
        );
    }
    let scored = if r.zones.is_empty() {
        "no ground-truth zones to score (the robot driver reports none)".to_string()
    } else {
        let paired = match (r.paired_differs(), r.correct_fraction_paired) {
            (true, Some(p)) => format!(" ({:.1} % paired by command)", p * 100.0),
            _ => String::new(),
        };
        format!(
            "right submodel selected {:.1} % of the time in zones{paired}",
            r.correct_fraction * 100.0
        )
    };
    let _ = writeln!(
        s,
        "{:.1} s {}, {} ticks; {scored}; largest device force {:.2} N.\n",
        r.duration,
        if r.deadlines.is_empty() {
            "simulated"
        } else {
            "in real time"
        },
        r.ticks,
        r.max_device_force
    );
    if let Some(d) = &r.dropped {
        dropped(&mut s, d);
    }
    let _ = writeln!(
        s,
        "## Switch timeline per ground-truth zone (cf. Fig. 7.1)\n"
    );
    let _ = writeln!(
        s,
        "| zone | object | submodel | from (s) | to (s) | switches (t s: mode -> submodel) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for z in &r.zones {
        let sw: Vec<String> = z
            .switches
            .iter()
            .map(|w| format!("{:.3}: {} -> {}", w.t, w.mode, w.submodel))
            .collect();
        let _ = writeln!(
            s,
            "| {}{}{} | {} | {} | {:.3} | {:.3} | {} |",
            z.zone,
            if z.revisit { " (again)" } else { "" },
            if z.dropped_ticks > 0 {
                format!(" ({} records not logged)", z.dropped_ticks)
            } else {
                String::new()
            },
            z.object.as_deref().unwrap_or("-"),
            z.submodel,
            z.start,
            z.end,
            if sw.is_empty() {
                "none".into()
            } else {
                sw.join("; ")
            }
        );
    }
    let _ = writeln!(s, "\n## Convergence time C_t (cf. Table 7.1, eq. 6.1)\n");
    let _ = writeln!(
        s,
        "Right submodel: the zone's submodel selected and, where it is placed on a map object, rendering that object within {:.0} mm of where the robot's object is.\n",
        super::RENDERED_SLACK * 1e3
    );
    // Paired figures only where they say something: with no delay on the
    // link they repeat the same-instant ones.
    let paired = r.paired_differs();
    let mut columns = vec![
        "zone",
        "C_t from entry (s)",
        "C_t from detection (s)",
        "right submodel (%)",
    ];
    if paired {
        columns.push("right, paired by command (%)");
    }
    header(&mut s, &columns);
    for z in &r.zones {
        let right_paired = if paired {
            format!(" {} |", opt(z.correct_fraction_paired, 100.0, 1))
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "| {}{} | {} | {} | {:.1} |{right_paired}",
            z.zone,
            if z.revisit { " (again)" } else { "" },
            opt(z.convergence_from_entry, 1.0, 3),
            opt(z.convergence_from_detection, 1.0, 3),
            z.correct_fraction * 100.0
        );
    }
    let _ = writeln!(
        s,
        "\n## Modelling accuracy NRMSE_F (cf. Table 7.3, eq. 6.2; JND 10 %)\n"
    );
    let mut columns = vec!["zone", "x (%)", "y (%)", "z (%)"];
    if paired {
        let _ = writeln!(
            s,
            "Under the link's delay the same-instant figures (rendered and measured force of one tick) include the delay; the paired ones compare the force rendered when each command was sent with the force the robot measured executing it.\n"
        );
        columns.extend(["paired x (%)", "paired y (%)", "paired z (%)"]);
    }
    columns.extend(["mass error (kg)", "mu error"]);
    header(&mut s, &columns);
    for z in &r.zones {
        let mut cells: Vec<String> = z.nrmse.iter().map(|n| opt(*n, 100.0, 1)).collect();
        if paired {
            cells.extend(z.nrmse_paired.iter().map(|n| opt(*n, 100.0, 1)));
        }
        let _ = writeln!(
            s,
            "| {}{} | {} | {} | {} |",
            z.zone,
            if z.revisit { " (again)" } else { "" },
            cells.join(" | "),
            opt(z.mass_error, 1.0, 3),
            opt(z.friction_error, 1.0, 3)
        );
    }
    let _ = writeln!(
        s,
        "\n## Parameters per zone\n\nThe last values rendered for the zone's submodel, by the names it declares, with the simulator's truth in brackets; parameter C_t is the time from entry until every parameter with a truth stays within 5 % (mass) or 0.02 (μ) of it.\n"
    );
    let _ = writeln!(s, "| zone | parameter C_t (s) | parameters |");
    let _ = writeln!(s, "|---|---|---|");
    for z in &r.zones {
        let values: Vec<String> = z
            .parameters
            .iter()
            .map(|p| {
                let unit = if p.unit == "-" {
                    String::new()
                } else {
                    format!(" {}", p.unit)
                };
                match p.truth {
                    Some(t) => format!("{} = {:.3}{unit} ({t:.3})", p.name, p.value),
                    None => format!("{} = {:.3}{unit}", p.name, p.value),
                }
            })
            .collect();
        let _ = writeln!(
            s,
            "| {}{} | {} | {} |",
            z.zone,
            if z.revisit { " (again)" } else { "" },
            opt(z.parameter_convergence, 1.0, 3),
            if values.is_empty() {
                "-".into()
            } else {
                values.join("; ")
            }
        );
    }
    detection(&mut s, r);
    let _ = writeln!(
        s,
        "\n## Rendering smoothness and noise floor\n\nThe NRMSE a perfect model would score given the sensor's noise over each zone's measured range, the largest one-tick change of the device force, and the RMS rate of the device force next to the measured one.\n"
    );
    let _ = writeln!(
        s,
        "| zone | noise floor x/y/z (%) | largest device step (N) | device rate RMS (N/s) | measured rate RMS (N/s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for z in &r.zones {
        let _ = writeln!(
            s,
            "| {}{} | {}/{}/{} | {:.3} | {:.1} | {:.1} |",
            z.zone,
            if z.revisit { " (again)" } else { "" },
            opt(z.noise_floor[0], 100.0, 1),
            opt(z.noise_floor[1], 100.0, 1),
            opt(z.noise_floor[2], 100.0, 1),
            z.max_device_step,
            z.device_rate_rms,
            z.measured_rate_rms
        );
    }
    for d in &r.deadlines {
        deadlines(&mut s, d);
    }
    if let Some(l) = &r.link {
        link(&mut s, l);
    }
    if let Some(m) = &r.map {
        if !m.given.is_empty() {
            given_map(&mut s, m);
        }
        if m.given.is_empty() || !m.objects.is_empty() {
            learned_map(&mut s, m);
        }
    }
    s
}

/// The map the run began with and the map touch left, against the world,
/// and the faults touch found, as a report section.
fn given_map(s: &mut String, m: &crate::mapping::MapReport) {
    let _ = writeln!(
        s,
        "\n## Map before and after touch\n\nEach object of the map the run began with (perceived, or wrong by a declared error) against the world object it stands for, as the run began and as touch left it: a surface's offset along the true normal and the angle between the normals, a cavity's axis offset and the angle between its walls and the true ones.\n"
    );
    let _ = writeln!(
        s,
        "| object | kind | truth | before: position (mm) | before: orientation (°) | after: position (mm) | after: orientation (°) |\n|---|---|---|---|---|---|---|"
    );
    let angle = |a: Option<f64>| a.map_or("-".into(), |a| format!("{a:.2}"));
    for g in &m.given {
        let after = m.after.iter().find(|a| a.object == g.object);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {} | {} | {} |",
            g.object,
            g.kind,
            g.truth.as_deref().unwrap_or("-"),
            g.position_error * 1e3,
            angle(g.orientation_error),
            after.map_or("-".into(), |a| format!("{:.2}", a.position_error * 1e3)),
            angle(after.and_then(|a| a.orientation_error)),
        );
    }
    if m.faults.is_empty() {
        return;
    }
    let _ = writeln!(s, "\n### Map faults\n");
    for f in &m.faults {
        let _ = writeln!(
            s,
            "- **{}**: the map held it {:.1} mm off (object {}), beyond the {:.0} mm within which touch corrects a given object; touch found it as object {} ({:.1} mm off), which the run renders where the robot meets it.",
            f.truth,
            f.given_error * 1e3,
            f.given,
            f.bound * 1e3,
            f.found,
            f.found_error * 1e3
        );
    }
}

/// The map learned from touch against the world, as a report section.
fn learned_map(s: &mut String, m: &crate::mapping::MapReport) {
    let _ = writeln!(
        s,
        "\n## Map learned from touch\n\nEach object the remote site learned (or corrected) against the world object it stands for: a surface's offset along the true normal and the angle between the normals, a cavity's axis offset and its largest wall error. The map as world objects is in learned-map.ron.\n"
    );
    let _ = writeln!(
        s,
        "| object | kind | truth | position error (mm) | orientation error (°) | wall error (mm) |\n|---|---|---|---|---|---|"
    );
    for o in &m.objects {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {} | {} |",
            o.object,
            o.kind,
            o.truth.as_deref().unwrap_or("-"),
            o.position_error * 1e3,
            o.orientation_error
                .map_or("-".into(), |a| format!("{a:.2}")),
            o.wall_error
                .map_or("-".into(), |w| format!("{:.2}", w * 1e3)),
        );
    }
    if m.objects.is_empty() {
        let _ = writeln!(s, "| - | nothing was learned | | | | |");
    }
}

/// The link's counts and figures, as a report section.
pub fn link(s: &mut String, l: &crate::record::LinkSummary) {
    let _ = writeln!(s, "\n## Link ({} ends in this process)\n", l.ends);
    let _ = writeln!(
        s,
        "| direction | sent | delivered | lost | overflowed | rejected | late |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (name, c) in [("commands", &l.commands), ("reports", &l.reports)] {
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} | {} | {} |",
            c.sent, c.delivered, c.lost, c.overflowed, c.rejected, c.late
        );
    }
    let _ = writeln!(
        s,
        "\n{} dropped by the sites as out of order.\n",
        l.out_of_order
    );
    for note in &l.notes {
        let _ = writeln!(s, "- {note}");
    }
}

/// The real-time executor's figures for one thread, as a report section.
pub fn deadlines(s: &mut String, d: &crate::runtime::Deadlines) {
    let _ = writeln!(
        s,
        "\n## Deadlines, {} (real time at {} Hz)\n",
        d.site, d.rate_hz
    );
    let cpu = d.cpu_fraction.map_or_else(String::new, |f| {
        format!(" The thread used {:.0} % of a core.", f * 100.0)
    });
    if d.paced_by_robot {
        // The robot's clock sets the pace: there is no schedule to be late
        // against, only the robot's period as the tick saw it.
        let _ = writeln!(
            s,
            "{} ticks paced by the robot's states: period median {}, jitter (p99 of |interval - median|) {}, {} states missed; tick time (wait for the state included) worst {:.1} µs.{cpu}\n",
            d.ticks,
            opt(d.period_median_s, 1e3, 3) + " ms",
            opt(d.period_jitter_p99_s, 1e3, 3) + " ms",
            d.missed_states,
            d.worst_tick_s * 1e6
        );
    } else {
        let _ = writeln!(
            s,
            "{} ticks, {} late ({:.2} %); worst lateness {:.3} ms; tick time median {:.1} µs, worst {:.1} µs.{cpu}\n",
            d.ticks,
            d.late,
            100.0 * d.late as f64 / (d.ticks.max(1)) as f64,
            d.worst_lateness_s * 1e3,
            d.median_tick_s * 1e6,
            d.worst_tick_s * 1e6
        );
        let _ = writeln!(s, "| finished | ticks |");
        let _ = writeln!(s, "|---|---|");
        for (label, n) in crate::runtime::Deadlines::BUCKETS
            .iter()
            .zip(d.lateness_histogram)
        {
            let _ = writeln!(s, "| {label} | {n} |");
        }
    }
    let _ = writeln!(s);
    for note in &d.notes {
        let _ = writeln!(s, "- {note}");
    }
}

/// The records a real-time run could not log, first, since every table
/// below is over the rest.
fn dropped(s: &mut String, d: &super::Dropped) {
    let _ = writeln!(
        s,
        "**{} tick records were not logged: the log writer fell behind the real-time run.** Every table below is over the records that were kept; a zone a gap touches says how many of its records are missing, and a switch or detection inside a gap is missing from the timeline.\n",
        d.ticks
    );
    let _ = writeln!(
        s,
        "| from (s) | to (s) | records | zones | switches lost | detections lost |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for g in &d.gaps {
        let _ = writeln!(
            s,
            "| {:.3} | {:.3} | {} | {} | {} | {} |",
            g.from,
            g.to,
            g.ticks,
            if g.zones.is_empty() {
                "-".to_string()
            } else {
                g.zones.join(", ")
            },
            g.switches,
            g.detections
        );
    }
    let itemised: u64 = d.gaps.iter().map(|g| g.ticks).sum();
    if itemised < d.ticks {
        let _ = writeln!(
            s,
            "\n{} more in gaps past the first {}.",
            d.ticks - itemised,
            super::MAX_GAPS
        );
    }
    let _ = writeln!(s);
}

/// The remote detection against the force per contact zone, and the false
/// remote detections.
fn detection(s: &mut String, r: &RunReport) {
    let _ = writeln!(
        s,
        "\n## Remote detection against the force\n\nWhen the measured force first left the remote site's free-space prediction by more than {:.1} N for 5 ms, when the remote site detected the zone, and the latency between them.\n",
        super::DEPARTURE_BOUND
    );
    let _ = writeln!(
        s,
        "| zone | force departure (s) | remote detection (s) | latency (s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for z in r
        .zones
        .iter()
        .filter(|z| z.zone == "Surface" || z.zone == "Cavity")
    {
        let _ = writeln!(
            s,
            "| {}{} | {} | {} | {} |",
            z.zone,
            if z.revisit { " (again)" } else { "" },
            opt(z.force_departure, 1.0, 3),
            opt(z.remote_detection, 1.0, 3),
            opt(z.detection_latency, 1.0, 3)
        );
    }
    if r.false_detections.is_empty() {
        let _ = writeln!(s, "\nFalse remote detections: none.");
    } else {
        let list: Vec<String> = r
            .false_detections
            .iter()
            .map(|f| format!("{:.3} s: {} (truth {})", f.t, f.submodel, f.truth))
            .collect();
        let _ = writeln!(s, "\nFalse remote detections: {}.", list.join("; "));
    }
}
