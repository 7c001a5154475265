//! The model manager's update and refinement on estimates that sit beyond
//! a submodel's declared range: one update, then quiet, not one per tick.

use mmt_framework::plugin::{
    Detection, EstimateReport, MapObject, PolicyInput, Site, SwitchMode, SwitchingPolicy,
    Transition, MAX_PARAMETERS,
};
use mmt_framework::registry::Configure;
use mmt_framework::signals::Vec3;
use mmt_policies::{ModelManager, ModelManagerConfig};

mod common;
use common::args;

fn detection(site: Site) -> Detection {
    Detection {
        t: 0.0,
        site,
        submodel: 1,
        object: Some(0),
        position: Vec3::new(0.5, 0.0, 0.04),
        transition: Transition::FreeToSurface,
    }
}

/// Modes of every selection over `ticks` ticks on the table, whose estimates
/// say μ = `mu` with a small error and a shrinking variance.
fn modes(config: ModelManagerConfig, mu: f64, ticks: usize) -> Vec<SwitchMode> {
    modes_with(config, mu, ticks, |k| if k % 2 == 0 { 0.01 } else { -0.01 })
}

/// [`modes`] with the a-priori error of tick `k` given by `error`.
fn modes_with(
    config: ModelManagerConfig,
    mu: f64,
    ticks: usize,
    error: fn(usize) -> f64,
) -> Vec<SwitchMode> {
    modes_per_channel(config, mu, ticks, |k, _| error(k), [1.0, 1.0])
}

/// [`modes`] with the a-priori error of tick `k` on channel `c` given by
/// `error(k, c)`, and channel `c`'s variances `variance_scale[c]` times
/// the shrinking one.
fn modes_per_channel(
    config: ModelManagerConfig,
    mu: f64,
    ticks: usize,
    error: impl Fn(usize, u8) -> f64,
    variance_scale: [f64; 2],
) -> Vec<SwitchMode> {
    let mut policy = ModelManager::configure(config, &args()).unwrap();
    let map = args().map;
    let mut out = Vec::new();
    for k in 0..ticks {
        let local = [detection(Site::Local)];
        let remote = [detection(Site::Remote)];
        let first = k == 1;
        let mut theta = [0.0; MAX_PARAMETERS];
        theta[..2].copy_from_slice(&[0.35, mu]);
        let estimates = [0u8, 1].map(|channel| EstimateReport {
            submodel: 1,
            channel,
            theta,
            parameters: 2,
            error: error(k, channel),
            variance: {
                let mut v = [0.0; MAX_PARAMETERS];
                v[..2].fill(variance_scale[channel as usize] / (1.0 + k as f64));
                v
            },
            regression: mmt_framework::plugin::Regression::UNINFORMATIVE,
        });
        let input = PolicyInput {
            t: k as f64 * 1e-3,
            local: if first { &local } else { &[] },
            remote: if first { &remote } else { &[] },
            estimates: if k >= 1 { &estimates } else { &[] },
            position: Vec3::new(0.5, 0.0, 0.05),
            robot: None,
            map: &map,
        };
        if let Some(sel) = policy.decide(&input) {
            assert!(sel.theta.iter().all(|v| v.is_finite()));
            out.push(sel.mode);
        }
    }
    out
}

fn count(modes: &[SwitchMode], mode: SwitchMode) -> usize {
    modes.iter().filter(|m| **m == mode).count()
}

#[test]
fn an_estimate_beyond_its_bound_is_refined_once_not_every_tick() {
    let refining = ModelManagerConfig {
        excitation: Some(0.05),
        refine: Some(0.05),
        ..Default::default()
    };
    let m = modes(refining.clone(), 5.0, 2000);
    assert_eq!(
        count(&m, SwitchMode::Detection),
        2,
        "{} selections",
        m.len()
    );
    assert_eq!(count(&m, SwitchMode::Update), 1, "{} selections", m.len());
    // Within the range, the same estimate is one update too.
    let m = modes(refining, 1.5, 2000);
    assert_eq!(count(&m, SwitchMode::Update), 1, "{} selections", m.len());
}

#[test]
fn a_residual_at_the_noise_level_is_ready_where_ree_never_is() {
    // A small bias the whole time: |mean| / max = 1, REE is never met.
    let biased = |_| 0.03;
    let ree_only = ModelManagerConfig {
        excitation: Some(0.05),
        ..Default::default()
    };
    let m = modes_with(ree_only.clone(), 0.3, 1000, biased);
    assert_eq!(count(&m, SwitchMode::Update), 0, "{m:?}");
    let residual = ModelManagerConfig {
        residual: Some(0.05),
        ..ree_only.clone()
    };
    let m = modes_with(residual.clone(), 0.3, 1000, biased);
    assert_eq!(count(&m, SwitchMode::Update), 1, "{m:?}");
    // A residual above the bound is not ready either.
    let m = modes_with(residual, 0.3, 1000, |_| 0.2);
    assert_eq!(count(&m, SwitchMode::Update), 0, "{m:?}");
}

#[test]
fn a_channel_the_estimate_hardly_weighs_does_not_hold_the_update_back() {
    // Channel 0 has converged (zero-mean errors); channel 1 carries a force
    // the submodel does not model (REE never met) and, its regressor small,
    // 30 times channel 0's variance: a 3 % weight in the sent θ.
    let error = |k: usize, c: u8| match c {
        0 if k % 2 == 0 => 0.01,
        0 => -0.01,
        _ => 0.3,
    };
    let excited = ModelManagerConfig {
        excitation: Some(0.05),
        ..Default::default()
    };
    let m = modes_per_channel(excited.clone(), 0.3, 1000, error, [1.0, 30.0]);
    assert_eq!(count(&m, SwitchMode::Update), 1, "{m:?}");
    // Informed as well as channel 0, its error does hold the update back.
    let m = modes_per_channel(excited, 0.3, 1000, error, [1.0, 2.0]);
    assert_eq!(count(&m, SwitchMode::Update), 0, "{m:?}");
    // The thesis's criterion (no excitation) asks it of every channel.
    let m = modes_per_channel(ModelManagerConfig::default(), 0.3, 1000, error, [1.0, 30.0]);
    assert_eq!(count(&m, SwitchMode::Update), 0, "{m:?}");
}

/// The free space's estimate, m = 0.35 kg, settling.
fn free_estimate(k: usize) -> EstimateReport {
    let mut theta = [0.0; MAX_PARAMETERS];
    theta[0] = 0.35;
    let mut variance = [0.0; MAX_PARAMETERS];
    variance[0] = 1.0 / (1.0 + k as f64);
    EstimateReport {
        submodel: 0,
        channel: (k % 3) as u8,
        theta,
        parameters: 1,
        error: if k % 2 == 0 { 0.01 } else { -0.01 },
        variance,
        regression: mmt_framework::plugin::Regression::UNINFORMATIVE,
    }
}

#[test]
fn a_remote_detection_holds_while_the_local_position_leaves_and_comes_back() {
    // Free space identified and stored; then the remote site detects the
    // table first (a learned map's first visit, or a local map that lost
    // an object under the proxy), the local position leaves it for one
    // tick (free space recalled) and comes back: the remote object is on
    // the table all along, so the table is rendered again at once, not
    // after a remote detection that will not come.
    let mut policy = ModelManager::configure(ModelManagerConfig::default(), &args()).unwrap();
    let map = args().map;
    let on_table = detection(Site::Local);
    let left = Detection {
        submodel: 0,
        object: None,
        transition: Transition::SurfaceToFree,
        ..on_table
    };
    let mut selections = Vec::new();
    for k in 0..1000 {
        let estimate = [free_estimate(k)];
        let (local, remote): (&[Detection], &[Detection]) = match k {
            500 => (&[], std::slice::from_ref(&on_table)),
            501 => (std::slice::from_ref(&on_table), &[]),
            502 => (std::slice::from_ref(&left), &[]),
            503 => (std::slice::from_ref(&on_table), &[]),
            _ => (&[], &[]),
        };
        let input = PolicyInput {
            t: k as f64 * 1e-3,
            local,
            remote,
            estimates: if k < 500 { &estimate } else { &[] },
            position: Vec3::new(0.5, 0.0, 0.05),
            robot: None,
            map: &map,
        };
        if let Some(sel) = policy.decide(&input) {
            selections.push((k, sel.mode, sel.submodel));
        }
    }
    let after: Vec<_> = selections.iter().filter(|(k, ..)| *k >= 500).collect();
    assert!(
        selections
            .iter()
            .any(|(k, mode, s)| *k < 500 && *mode == SwitchMode::Update && *s == 0),
        "free space never stored: {selections:?}"
    );
    assert_eq!(
        after,
        [
            &(501, SwitchMode::Detection, 1),
            &(502, SwitchMode::Recall, 0),
            &(503, SwitchMode::Detection, 1)
        ],
        "{selections:?}"
    );
}

/// Selections (tick, mode, submodel) when the local site detects the table
/// at tick 100 and the remote site's detection arrives a round trip later,
/// at tick 600 (250 ms each way at 1 kHz), after which the table's
/// estimates come and converge.
fn a_round_trip_late(config: ModelManagerConfig) -> Vec<(usize, SwitchMode, u16)> {
    let mut policy = ModelManager::configure(config, &args()).unwrap();
    let map = args().map;
    let local = [detection(Site::Local)];
    let remote = [detection(Site::Remote)];
    let mut out = Vec::new();
    for k in 0..2000 {
        let mut theta = [0.0; MAX_PARAMETERS];
        theta[..2].copy_from_slice(&[0.35, 0.3]);
        let estimates = [0u8, 1].map(|channel| EstimateReport {
            submodel: 1,
            channel,
            theta,
            parameters: 2,
            error: if k % 2 == 0 { 0.01 } else { -0.01 },
            variance: {
                let mut v = [0.0; MAX_PARAMETERS];
                v[..2].fill(1.0 / (1.0 + (k as f64 - 600.0).max(0.0)));
                v
            },
            regression: mmt_framework::plugin::Regression::UNINFORMATIVE,
        });
        let input = PolicyInput {
            t: k as f64 * 1e-3,
            local: if k == 100 { &local } else { &[] },
            remote: if k == 600 { &remote } else { &[] },
            estimates: if k >= 600 { &estimates } else { &[] },
            position: Vec3::new(0.5, 0.0, 0.05),
            robot: None,
            map: &map,
        };
        if let Some(sel) = policy.decide(&input) {
            out.push((k, sel.mode, sel.submodel));
        }
    }
    out
}

#[test]
fn rendering_on_the_local_detection_does_not_wait_a_round_trip() {
    let thesis = a_round_trip_late(ModelManagerConfig::default());
    let table = |s: &[(usize, SwitchMode, u16)]| {
        s.iter()
            .filter(|(_, m, sub)| *sub == 1 && *m == SwitchMode::Detection)
            .map(|(k, ..)| *k)
            .collect::<Vec<_>>()
    };
    // Both sites agree first (§5.3.5): the table is rendered from tick 600.
    assert_eq!(table(&thesis), [600], "{thesis:?}");
    let local_led = a_round_trip_late(ModelManagerConfig {
        render_on_local_detection: true,
        ..Default::default()
    });
    // From the local detection; the remote one does not detect it again.
    assert_eq!(table(&local_led), [100], "{local_led:?}");
    // Its estimates still update it, as they do the thesis's.
    for s in [&thesis, &local_led] {
        assert!(
            s.iter()
                .any(|(k, m, sub)| *k > 600 && *m == SwitchMode::Update && *sub == 1),
            "{s:?}"
        );
    }
}

#[test]
fn a_remote_detection_in_the_tick_of_a_recall_is_not_lost() {
    // Free space stored; both sites on table 0 (a pocket's rim on MuJoCo);
    // then in one tick the local model leaves it (free space recalled) and
    // the remote site detects table 1 (the pocket beside it), which the
    // local detector finds a tick later: both agree, so it is rendered.
    let mut args = args();
    let beside = MapObject {
        object: 1,
        ..args.map[0]
    };
    args.map.push(beside);
    args.map_capacity = 2;
    let mut policy = ModelManager::configure(ModelManagerConfig::default(), &args).unwrap();
    let on = |object| Detection {
        object: Some(object),
        ..detection(Site::Local)
    };
    let remote_on = |object| Detection {
        site: Site::Remote,
        ..on(object)
    };
    let left = Detection {
        submodel: 0,
        object: None,
        transition: Transition::SurfaceToFree,
        ..on(0)
    };
    let mut selections = Vec::new();
    for k in 0..700 {
        let estimate = [free_estimate(k)];
        let (local, remote): (Vec<Detection>, Vec<Detection>) = match k {
            500 => (vec![on(0)], vec![remote_on(0)]),
            600 => (vec![left], vec![remote_on(1)]),
            601 => (vec![on(1)], vec![]),
            _ => (vec![], vec![]),
        };
        let input = PolicyInput {
            t: k as f64 * 1e-3,
            local: &local,
            remote: &remote,
            estimates: if k < 500 { &estimate } else { &[] },
            position: Vec3::new(0.5, 0.0, 0.05),
            robot: None,
            map: &args.map,
        };
        if let Some(sel) = policy.decide(&input) {
            selections.push((k, sel.mode, sel.submodel));
        }
    }
    let after: Vec<_> = selections.iter().filter(|(k, ..)| *k >= 500).collect();
    assert_eq!(
        after,
        [
            &(500, SwitchMode::Detection, 1),
            &(600, SwitchMode::Recall, 0),
            &(601, SwitchMode::Detection, 1)
        ],
        "{selections:?}"
    );
}
