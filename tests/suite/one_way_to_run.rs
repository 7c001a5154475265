//! One entry point builds and executes a run: `Run::build` for
//! the sites this process runs, `Run::execution` for the clock a run can
//! take, `Run::execute` through the executor that needs, one `Outcome`.

use mmt_framework::runtime::{Execution, RealTimeOptions, Run, Sites};

fn environment() -> (
    mmt_framework::config::Environment,
    mmt_framework::registry::Registry,
) {
    let mut registry = mmt_all::registry().unwrap();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/environments/short_proactive.ron");
    let env = mmt_framework::config::load(&path, &mut registry).unwrap();
    (env, registry)
}

fn options(max_seconds: f64) -> RealTimeOptions {
    RealTimeOptions {
        rate_hz: 1000.0,
        max_seconds,
        sched_fifo: None,
        lock_memory: false,
    }
}

#[test]
fn both_sites_over_a_delay_line_run_in_virtual_time_unless_real_time_is_asked() {
    let (env, registry) = environment();
    let run = Run::build(&env, &registry, Sites::Both).unwrap();
    let fallback = options(1.0);
    assert_eq!(
        run.execution(None, 500, fallback, false),
        Execution::Virtual { max_ticks: 500 }
    );
    let asked = options(0.3);
    assert_eq!(
        run.execution(Some(asked), 500, fallback, false),
        Execution::RealTime(asked)
    );
    assert_eq!(run.rate_hz(), env.run.rate_hz);
    assert!(
        run.session_length().is_some(),
        "the scripted operator knows it"
    );
}

#[test]
fn a_run_executes_the_same_system_in_virtual_and_in_real_time() {
    let (env, registry) = environment();
    let mut virtual_records = Vec::new();
    let run = Run::build(&env, &registry, Sites::Both).unwrap();
    let done = run.execute(Execution::Virtual { max_ticks: 400 }, &mut |r| {
        virtual_records.push(r);
        true
    });
    assert!(done.stop.is_none(), "{:?}", done.stop);
    assert_eq!(virtual_records.len(), 400);
    assert!(done.deadlines.is_empty(), "no deadlines in virtual time");
    assert_eq!(done.link.ends, "both");
    assert!(done.link.commands.sent >= 400, "{:?}", done.link);

    // The sink's `false` ends a virtual run.
    let run = Run::build(&env, &registry, Sites::Both).unwrap();
    let mut n = 0;
    let done = run.execute(Execution::Virtual { max_ticks: 400 }, &mut |_| {
        n += 1;
        n < 10
    });
    assert!(done.stop.is_none());
    assert_eq!(n, 10);

    let mut real_records = 0;
    let run = Run::build(&env, &registry, Sites::Both).unwrap();
    let done = run.execute(Execution::RealTime(options(0.2)), &mut |_| {
        real_records += 1;
        true
    });
    assert!(done.stop.is_none(), "{:?}", done.stop);
    assert_eq!(done.deadlines.len(), 2, "a thread for each site");
    assert!(real_records > 100, "{real_records}");
    assert_eq!(done.link.ends, "both");
}

#[test]
fn one_site_of_a_two_process_run_needs_a_link_with_that_end() {
    // The delay line joins two sites in one process: it has no end for a
    // site alone, and the build says so rather than running half a run.
    let (env, registry) = environment();
    for sites in [Sites::Local, Sites::Remote] {
        let err = Run::build(&env, &registry, sites).err().expect("refused");
        assert!(
            err.to_string()
                .contains("`--site` needs a link between processes"),
            "{err}"
        );
    }
}
