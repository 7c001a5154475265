//! Without a robot: a clear connection error in bounded time, never a hang;
//! without the `franka` feature: a clear error saying how to get it.

use mmt_framework::plugin::{RigArgs, RobotArgs};
use mmt_framework::registry::Configure;
use mmt_franka::{probe, Franka, FrankaConfig};
use std::time::{Duration, Instant};

fn args() -> RobotArgs {
    RobotArgs {
        rate_hz: 1000.0,
        seed: 1,
        start: None,
        // A real robot: no world to simulate.
        rig: RigArgs::default(),
    }
}

/// A local port nothing listens on.
fn closed_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    l.local_addr().unwrap().port()
}

#[test]
fn a_closed_port_is_a_clear_error_at_once() {
    let address = format!("127.0.0.1:{}", closed_port());
    let started = Instant::now();
    let e = probe(&address, Duration::from_secs(2)).unwrap_err();
    assert!(started.elapsed() < Duration::from_secs(1));
    assert!(
        e.starts_with(&format!(
            "cannot connect to the Franka control box at {address} within 2.0 s"
        )),
        "{e}"
    );
    assert!(e.contains("FCI is activated in Desk"), "{e}");
}

#[test]
fn an_unreachable_address_gives_up_within_the_timeout() {
    // TEST-NET-1 (RFC 5737): never routed, so the connect cannot complete.
    let started = Instant::now();
    let e = probe("192.0.2.1", Duration::from_millis(300)).unwrap_err();
    assert!(
        started.elapsed() < Duration::from_secs(2),
        "{:?}",
        started.elapsed()
    );
    assert!(e.contains("192.0.2.1:1337"), "{e}");
}

#[test]
fn an_unresolvable_name_is_a_clear_error() {
    let e = probe("no-such-franka.invalid", Duration::from_millis(300)).unwrap_err();
    assert!(
        e.contains("cannot resolve the Franka control box address"),
        "{e}"
    );
}

#[cfg(feature = "franka")]
#[test]
fn configuring_without_a_robot_fails_cleanly() {
    let config = FrankaConfig {
        address: format!("127.0.0.1:{}", closed_port()),
        connect_timeout_s: 0.5,
        ..Default::default()
    };
    let started = Instant::now();
    let e = Franka::configure(config, &args()).err().unwrap();
    assert!(started.elapsed() < Duration::from_secs(2));
    assert!(
        e.contains("cannot connect to the Franka control box"),
        "{e}"
    );
}

#[cfg(not(feature = "franka"))]
#[test]
fn without_the_feature_the_kind_says_how_to_get_it() {
    let e = Franka::configure(FrankaConfig::default(), &args())
        .err()
        .unwrap();
    assert!(e.contains("--features franka"), "{e}");
}
