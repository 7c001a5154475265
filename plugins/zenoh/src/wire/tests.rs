use super::*;
use mmt_framework::geometry::{Cavity, Geometry, Plane};
use mmt_framework::plugin::{
    Detection, EstimateReport, GroundTruth, MapObject, Regression, Site, Transition, TrueZone,
};
use mmt_framework::signals::{Vec2, Vec3};
use proptest::prelude::*;

const KEY: &[u8] = b"0123456789abcdef0123456789abcdef";
const CMD: &str = "mmt/test/command";

fn report(seed: f64) -> ReportMsg {
    let v = |k: f64| Vec3::new(seed + k, -seed * k, 0.5 * k);
    let mut estimates = [None; MAX_REPORTS];
    estimates[0] = Some(EstimateReport {
        submodel: 2,
        channel: 1,
        theta: [0.8, 0.3, seed, 0.0],
        parameters: 3,
        error: -0.01 * seed,
        variance: [1e-3, 2e-2, seed, 0.0],
        regression: Regression {
            phi: [0.1 * seed, -9.81, 0.0, 0.0],
            y: 3.5 - seed,
        },
    });
    estimates[5] = Some(EstimateReport {
        submodel: 0,
        channel: 0,
        theta: [seed; MAX_PARAMETERS],
        parameters: 1,
        error: 1e-9,
        variance: [0.5; MAX_PARAMETERS],
        regression: Regression::default(),
    });
    ReportMsg {
        seq: 77,
        sent: 12.345,
        command: 76,
        state: RobotState {
            t: seed,
            position: v(1.0),
            velocity: v(2.0),
            wrench: Wrench {
                force: v(3.0),
                torque: v(4.0),
            },
        },
        estimates,
        detection: Some(Detection {
            t: 3.0,
            site: Site::Remote,
            submodel: 1,
            object: Some(4),
            position: v(5.0),
            transition: Transition::FreeToCavity,
        }),
        truth: Some(GroundTruth {
            zone: TrueZone::Surface,
            object: None,
            mass: 0.8,
            kinetic_friction: 0.3,
            static_friction: 0.45,
        }),
        map: Some(MapObject {
            object: 17,
            submodel: 1,
            geometry: Geometry::Plane(Plane::oriented(
                v(6.0),
                Vec3::new(0.6, 0.0, 0.8),
                0.3,
                Vec2::new(0.1, 0.2),
            )),
        }),
    }
}

#[test]
fn every_kind_round_trips_exactly() {
    let c = Codec::new(KEY);
    let cmd = CommandMsg {
        seq: 9,
        sent: 0.25,
        target: Vec3::new(0.3, -0.1, 0.2),
    };
    let f = c.command(CMD, &cmd);
    assert_eq!(f.as_bytes().len(), HEADER + COMMAND_BODY + TAG);
    assert_eq!(c.open(CMD, f.as_bytes()), Ok(Payload::Command(cmd)));
    let echo = Echo {
        sent: 0.5,
        held: 0.001,
    };
    let r = report(0.7);
    let f = c.report("mmt/test/report", &r, echo);
    assert_eq!(f.as_bytes().len(), MAX_FRAME);
    assert_eq!(
        c.open("mmt/test/report", f.as_bytes()),
        Ok(Payload::Report(r, echo))
    );
    let mut quiet = r;
    quiet.detection = None;
    quiet.truth = None;
    quiet.estimates = [None; MAX_REPORTS];
    quiet.map = Some(MapObject {
        object: 2,
        submodel: 2,
        geometry: Geometry::Cavity(Cavity {
            centre: Vec2::new(0.55, 0.2),
            clearance: Vec2::new(0.001, 0.002),
            top: 0.14,
            floor: 0.11,
            yaw: 0.2,
        }),
    });
    let f = c.report("mmt/test/report", &quiet, echo);
    assert_eq!(
        c.open("mmt/test/report", f.as_bytes()),
        Ok(Payload::Report(quiet, echo))
    );
    let hello = c.seal(CMD, Unsealed::hello(2, 0.5, &[7; NONCE], &[9; NONCE]));
    assert_eq!(hello.as_bytes().len(), HEADER + HELLO_BODY + TAG);
    assert_eq!(kind_of(hello.as_bytes()), Ok(Kind::Hello as u8));
    assert_eq!(
        c.open(CMD, hello.as_bytes()),
        Ok(Payload::Hello([7; NONCE], [9; NONCE]))
    );
    for (kind, expect) in [
        (Kind::Heartbeat, Payload::Heartbeat(3, 1.5)),
        (Kind::Goodbye, Payload::Goodbye(3, 1.5)),
    ] {
        let f = c.signal(CMD, kind, 3, 1.5);
        assert_eq!(c.open(CMD, f.as_bytes()), Ok(expect));
    }
}

#[test]
fn another_key_another_key_expression_or_a_flipped_bit_is_refused() {
    let c = Codec::new(KEY);
    let f = c.command(
        CMD,
        &CommandMsg {
            seq: 1,
            sent: 0.0,
            target: Vec3::new(0.9, 0.9, 0.9),
        },
    );
    let intruder = Codec::new(b"not the key");
    assert_eq!(intruder.open(CMD, f.as_bytes()), Err(Rejection::Tag));
    assert_eq!(
        c.open("mmt/other-rig/command", f.as_bytes()),
        Err(Rejection::Tag)
    );
    assert_eq!(c.open("mmt/test/report", f.as_bytes()), Err(Rejection::Tag));
    for i in [4, 8, 16, 24, 40, f.as_bytes().len() - 1] {
        let mut b = f.as_bytes().to_vec();
        b[i] ^= 0x01;
        assert_eq!(c.open(CMD, &b), Err(Rejection::Tag), "bit at byte {i}");
    }
    assert_eq!(c.open(CMD, &f.as_bytes()[..20]), Err(Rejection::NotAFrame));
    assert_eq!(
        c.open(CMD, b"hello, robot, please move to (1,1,1) ......"),
        Err(Rejection::NotAFrame)
    );
}

#[test]
fn a_frame_of_another_schema_version_is_refused_before_its_tag_is_checked() {
    let newer = Codec::with_schema(KEY, SCHEMA_VERSION + 1);
    let f = newer.signal(CMD, Kind::Heartbeat, 1, 0.0);
    let c = Codec::new(KEY);
    let e = c.open(CMD, f.as_bytes()).unwrap_err();
    assert_eq!(e, Rejection::Schema(SCHEMA_VERSION + 1));
    assert!(
        e.to_string()
            .contains(&format!("this build speaks {SCHEMA_VERSION}")),
        "{e}"
    );
}

#[test]
fn an_authentic_but_non_finite_command_is_refused() {
    let c = Codec::new(KEY);
    let f = c.command(
        CMD,
        &CommandMsg {
            seq: 1,
            sent: 0.0,
            target: Vec3::new(f64::NAN, 0.0, 0.0),
        },
    );
    assert_eq!(
        c.open(CMD, f.as_bytes()),
        Err(Rejection::Malformed("non-finite command"))
    );
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

#[test]
fn a_session_frame_round_trips_and_shows_nothing_of_its_content() {
    let session = [5u8; 32];
    let c = SessionCodec::new(&session, CMD);
    let cmd = CommandMsg {
        seq: 0x0102_0304_0506_0708,
        sent: 12.625,
        target: Vec3::new(0.123456789, -0.25, 0.3),
    };
    let f = c.seal(Unsealed::command(&cmd), 7);
    assert_eq!(
        f.as_bytes().len(),
        HEADER + COMMAND_BODY + COUNTER + AEAD_TAG
    );
    assert_eq!(c.open(f.as_bytes()), Ok((Payload::Command(cmd), 7)));
    for secret in [
        &cmd.target.x.to_le_bytes()[..],
        &cmd.target.y.to_le_bytes(),
        &cmd.seq.to_le_bytes(),
        &cmd.sent.to_le_bytes(),
    ] {
        assert!(!contains(f.as_bytes(), secret), "{secret:?} in clear");
    }
    let echo = Echo {
        sent: 0.5,
        held: 0.001,
    };
    let r = report(0.7);
    let rc = SessionCodec::new(&session, "mmt/test/report");
    let f = rc.seal(Unsealed::report(&r, echo), 1);
    assert_eq!(rc.open(f.as_bytes()), Ok((Payload::Report(r, echo), 1)));
    assert!(!contains(f.as_bytes(), &0.8f64.to_le_bytes()));
    let f = c.seal(Unsealed::signal(Kind::Goodbye, 3, 1.5), u64::MAX);
    assert_eq!(
        c.open(f.as_bytes()),
        Ok((Payload::Goodbye(3, 1.5), u64::MAX))
    );
}

#[test]
fn a_session_frame_opens_only_in_its_session_and_direction_and_unaltered() {
    let c = SessionCodec::new(&[5; 32], CMD);
    let f = c.seal(
        Unsealed::command(&CommandMsg {
            seq: 1,
            sent: 0.0,
            target: Vec3::new(0.9, 0.9, 0.9),
        }),
        1,
    );
    let bytes = f.as_bytes();
    assert_eq!(
        SessionCodec::new(&[6; 32], CMD).open(bytes),
        Err(Rejection::Tag)
    );
    assert_eq!(
        SessionCodec::new(&[5; 32], "mmt/test/report").open(bytes),
        Err(Rejection::Tag)
    );
    for i in 0..bytes.len() {
        let mut b = bytes.to_vec();
        b[i] ^= 0x10;
        assert!(c.open(&b).is_err(), "bit at byte {i}");
    }
    assert!(c.open(&bytes[..bytes.len() - 1]).is_err());
    // The long-term codec's frames are not session frames.
    let long_term = Codec::new(KEY).command(CMD, &CommandMsg::default());
    assert!(c.open(long_term.as_bytes()).is_err());
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_open_in_a_session(bytes in proptest::collection::vec(any::<u8>(), 0..900)) {
        let c = SessionCodec::new(&[5; 32], CMD);
        prop_assert!(c.open(&bytes).is_err());
    }

    #[test]
    fn arbitrary_bytes_never_panic_and_never_pass(bytes in proptest::collection::vec(any::<u8>(), 0..700)) {
        let c = Codec::new(KEY);
        prop_assert!(c.open(CMD, &bytes).is_err());
    }

    #[test]
    fn reports_round_trip(seed in -1e3f64..1e3, seq in any::<u64>()) {
        let c = Codec::new(KEY);
        let mut r = report(seed);
        r.seq = seq;
        let echo = Echo { sent: seed, held: 1e-3 };
        let f = c.report(CMD, &r, echo);
        prop_assert_eq!(c.open(CMD, f.as_bytes()), Ok(Payload::Report(r, echo)));
    }
}
