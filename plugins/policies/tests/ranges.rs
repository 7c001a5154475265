//! Whatever the estimates and detections (wild values, NaN, infinities, any
//! order of zones), neither policy renders or stores a parameter outside the
//! range its submodel declares, and nothing it selects is non-finite.

use mmt_framework::plugin::{
    Detection, EstimateReport, PolicyInput, Site, SwitchingPolicy, Transition, MAX_PARAMETERS,
};
use mmt_framework::registry::Configure;
use mmt_framework::signals::Vec3;
use mmt_policies::{
    ModelManager, ModelManagerConfig, MultipleModel, MultipleModelConfig, ReeSelector,
    ReeSelectorConfig,
};
use proptest::prelude::*;

mod common;
use common::args;

/// A parameter estimate: mostly wild finite values, sometimes not finite.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -1e3..1e3f64,
        8 => -3.0..3.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(-1e308),
    ]
}

/// An a-priori error: mostly small (so that REE is met and the policies
/// do select), sometimes NaN.
fn error() -> impl Strategy<Value = f64> {
    prop_oneof![30 => -1.0..1.0f64, 30 => 0.4..0.6f64, 1 => Just(f64::NAN)]
}

/// One tick: the estimate's submodel, channel, θ, error and variance, and the
/// local and remote detections (of a submodel) if any.
type Tick = (u16, u8, [f64; 2], f64, f64, Option<u16>, Option<u16>);

/// Ticks of either submodel's estimates, with a detection now and then.
fn tick() -> impl Strategy<Value = Tick> {
    (
        0u16..2,
        0u8..3,
        [value(), value()],
        error(),
        prop_oneof![1 => Just(f64::NAN), 10 => 1e-9..1e3f64],
        proptest::option::weighted(0.05, 0u16..2),
        proptest::option::weighted(0.05, 0u16..2),
    )
}

fn detection(submodel: u16, site: Site) -> Detection {
    Detection {
        t: 0.0,
        site,
        submodel,
        object: (submodel == 1).then_some(0),
        position: Vec3::new(0.5, 0.0, 0.04),
        transition: if submodel == 1 {
            Transition::FreeToSurface
        } else {
            Transition::SurfaceToFree
        },
    }
}

/// Feeds `ticks` to `policy`, checking every selection; returns how many
/// selections it made.
fn drive(policy: &mut dyn SwitchingPolicy, ticks: &[Tick]) -> usize {
    let ranges = args().ranges;
    let map = args().map;
    let mut selections = 0;
    for (k, &(s, c, th, e, var, local, remote)) in ticks.iter().enumerate() {
        let n = if s == 0 { 1 } else { 2 };
        let mut theta = [0.0; MAX_PARAMETERS];
        theta[..n].copy_from_slice(&th[..n]);
        let mut variance = [0.0; MAX_PARAMETERS];
        variance[..n].fill(var);
        let estimate = EstimateReport {
            submodel: s,
            channel: c.min(if s == 0 { 2 } else { 1 }),
            theta,
            parameters: n as u8,
            error: e,
            variance,
            // A row whose prediction under θ is the error given.
            regression: mmt_framework::plugin::Regression {
                phi: [1.0, 0.0, 0.0, 0.0],
                y: theta[0] + e,
            },
        };
        let local: Vec<Detection> = local
            .map(|s| detection(s, Site::Local))
            .into_iter()
            .collect();
        let remote: Vec<Detection> = remote
            .map(|s| detection(s, Site::Remote))
            .into_iter()
            .collect();
        let out = policy.decide(&PolicyInput {
            t: k as f64 * 1e-3,
            local: &local,
            remote: &remote,
            estimates: &[estimate],
            position: Vec3::new(0.5, 0.0, 0.04),
            robot: Some(Vec3::new(0.5, 0.0, 0.04)),
            map: &map,
        });
        if let Some(sel) = out {
            selections += 1;
            let r = &ranges[sel.submodel as usize];
            for (i, (lo, hi)) in r.iter().enumerate() {
                let v = sel.theta[i];
                assert!(v.is_finite(), "tick {k}: {sel:?}");
                assert!(
                    v >= *lo && v <= *hi,
                    "tick {k}: θ[{i}] = {v} outside [{lo}, {hi}]"
                );
            }
        }
    }
    selections
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_model_manager_never_selects_an_unphysical_value(
        ticks in proptest::collection::vec(tick(), 50..400),
        excitation in proptest::option::of(0.01..0.5f64),
        refine in proptest::option::of(0.01..0.5f64),
        residual in proptest::option::of(0.01..2.0f64),
        render_on_local_detection in proptest::bool::ANY,
    ) {
        let config = ModelManagerConfig {
            recall: true,
            excitation,
            refine,
            residual,
            render_on_local_detection,
        };
        let mut policy = ModelManager::configure(config, &args()).unwrap();
        drive(&mut policy, &ticks);
    }

    #[test]
    fn the_multiple_model_policy_never_selects_an_unphysical_value(
        ticks in proptest::collection::vec(tick(), 50..400),
        dwell in 0.0..0.05f64,
        refine in proptest::option::of(0.01..0.5f64),
    ) {
        let config = MultipleModelConfig { dwell, refine, ..MultipleModelConfig::default() };
        let mut policy = MultipleModel::configure(config, &args()).unwrap();
        let selections = drive(&mut policy, &ticks);
        // It always renders something: free space from the first tick.
        prop_assert!(selections >= 1);
        let total: f64 = policy.belief().iter().sum();
        prop_assert!((total - 1.0).abs() < 1e-9, "probabilities sum to {}", total);
    }

    #[test]
    fn the_ree_selector_never_selects_an_unphysical_value(
        ticks in proptest::collection::vec(tick(), 50..400),
    ) {
        let mut policy = ReeSelector::configure(ReeSelectorConfig {}, &args()).unwrap();
        drive(&mut policy, &ticks);
    }
}

/// Guards the properties above against passing vacuously: over 64 inputs
/// drawn as they draw theirs (a fixed seed, so that it cannot flake), most
/// make both policies select estimated values beyond the start. Not every
/// input does: one whose free-space errors never balance inside the REE
/// window is never "converged", and that is right.
#[test]
fn the_policies_do_select_estimated_values_under_this_input() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
    let mut runner = TestRunner::new_with_rng(
        ProptestConfig::default(),
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let strategy = proptest::collection::vec(tick(), 400..401);
    let (mut managed, mut selected) = (0, 0);
    for _ in 0..64 {
        let ticks = strategy.new_tree(&mut runner).unwrap().current();
        let config = ModelManagerConfig {
            recall: true,
            excitation: None,
            refine: Some(0.05),
            residual: None,
            render_on_local_detection: false,
        };
        let mut manager = ModelManager::configure(config, &args()).unwrap();
        managed += usize::from(drive(&mut manager, &ticks) > 1);
        let mut selector = ReeSelector::configure(ReeSelectorConfig {}, &args()).unwrap();
        selected += usize::from(drive(&mut selector, &ticks) > 0);
    }
    assert!(
        managed >= 48,
        "the model manager selected on {managed} of 64"
    );
    assert!(
        selected >= 48,
        "the REE selector selected on {selected} of 64"
    );
}
