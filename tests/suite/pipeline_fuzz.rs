//! A structure-aware fuzz of the whole pipeline: environment
//! files generated from the grammar of worlds, systems, scenarios and run
//! settings. Whatever `check` (the loader) accepts must build and run a
//! few simulated seconds sanely: no internal error, no panic, no safe stop,
//! every logged value finite and every device force within its limit. What
//! it refuses must be a located diagnostic. `MMT_FUZZ_CASES` runs more,
//! `MMT_FUZZ_SEED` others.

use mmt_framework::config;
use mmt_framework::registry::Registry;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::cell::{Cell, RefCell};
use std::fmt::Write as _;
use std::path::Path;

/// The simulated omega.6's force limit, N (environments/rigs/sim.ron).
const DEVICE_LIMIT: f64 = 12.0;

#[derive(Clone, Debug)]
enum Object {
    Surface {
        at: [f64; 3],
        size: [f64; 2],
        thickness: f64,
        /// None: the default, up (most tables).
        normal: Option<[f64; 3]>,
        yaw: f64,
    },
    Block {
        at: [f64; 3],
        size: [f64; 3],
        pocket: [f64; 3],
        yaw: f64,
    },
}

#[derive(Clone, Debug)]
struct Generated {
    system: &'static str,
    objects: Vec<(Object, f64, f64, u8)>,
    grasped: (f64, f64, f64),
    start: [f64; 3],
    steps: Vec<String>,
    rate: f64,
    scaling: f64,
    seed: u64,
}

fn point() -> impl Strategy<Value = [f64; 3]> {
    (0.2..0.75f64, -0.35..0.35f64, -0.05..0.55f64).prop_map(|(x, y, z)| [x, y, z])
}

/// An object, its friction (mu_k and mu_s - mu_k) and a die for its
/// submodel (mostly the one that models its shape).
fn object(band: usize) -> impl Strategy<Value = (Object, f64, f64, u8)> {
    // One x band per object, so that most worlds do not overlap.
    let x0 = 0.2 + 0.2 * band as f64;
    let surface = (
        x0..x0 + 0.1,
        -0.2..0.2f64,
        -0.05..0.15f64,
        0.05..0.2f64,
        0.05..0.5f64,
        0.005..0.08f64,
    )
        .prop_flat_map(|(x, y, z, sx, sy, t)| {
            // Half the surfaces face another way: walls, slopes, ceilings,
            // and now and then a normal too short to be one.
            let normal = prop::option::of((-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64));
            (normal, prop_oneof![Just(0.0), -3.2..3.2f64]).prop_map(move |(n, yaw)| {
                Object::Surface {
                    at: [x, y, z],
                    size: [sx, sy],
                    thickness: t,
                    normal: n.map(|(a, b, c)| [a, b, c]),
                    yaw,
                }
            })
        });
    let block = (
        x0..x0 + 0.1,
        -0.2..0.2f64,
        -0.05..0.1f64,
        0.1..0.19f64,
        0.05..0.2f64,
        0.0..1.0f64,
        0.1..0.9f64,
        prop_oneof![Just(0.0), -3.2..3.2f64],
    )
        .prop_map(|(x, y, z, s, h, w, d, yaw)| {
            let pocket = 0.08 + w * (s - 0.09);
            Object::Block {
                at: [x, y, z],
                size: [s, s, h],
                pocket: [pocket, pocket, d * h],
                yaw,
            }
        });
    (
        prop_oneof![surface, block],
        0.0..1.0f64,
        0.0..0.3f64,
        0u8..10,
    )
}

fn step() -> impl Strategy<Value = String> {
    let axis = prop_oneof![Just("X"), Just("Y"), Just("Z")];
    prop_oneof![
        (point(), prop::option::of(0.01..1.5f64)).prop_map(|(p, v)| format!(
            "MoveTo(target: ({:.4}, {:.4}, {:.4}){})",
            p[0],
            p[1],
            p[2],
            v.map_or(String::new(), |v| format!(", speed: {v:.3}"))
        )),
        (0.0..25.0f64, 0.0..1.0f64)
            .prop_map(|(f, d)| format!("PressDown(force: {f:.2}, duration: {d:.2})")),
        (axis.clone(), -0.15..0.15f64, 0.01..0.5f64)
            .prop_map(|(a, d, v)| format!("Slide(axis: {a}, distance: {d:.3}, speed: {v:.3})")),
        (0.001..0.3f64).prop_map(|h| format!("Lift(height: {h:.3})")),
        (0.001..0.05f64).prop_map(|d| format!("Insert(depth: {d:.3})")),
        (axis.clone(), 0.001..0.05f64, 1usize..4)
            .prop_map(|(a, m, c)| format!("Rub(axis: {a}, amplitude: {m:.3}, cycles: {c})")),
        (axis, -8.0..8.0f64).prop_map(|(a, f)| format!("PushSide(axis: {a}, force: {f:.2})")),
        (0usize..4, 0.0..25.0f64)
            .prop_map(|(o, f)| format!("PushAgainst(object: \"object{o}\", force: {f:.2})")),
        (point(), -0.15..0.15f64).prop_map(|(d, l)| format!(
            "Slide(direction: ({:.3}, {:.3}, {:.3}), distance: {l:.3})",
            d[0] - 0.5,
            d[1],
            d[2] - 0.25
        )),
        (0.0..0.8f64).prop_map(|d| format!("Hold(duration: {d:.2})")),
    ]
}

fn generated() -> impl Strategy<Value = Generated> {
    let systems = prop_oneof![
        Just("environments/systems/reactive.ron"),
        Just("environments/systems/proactive.ron"),
        Just("environments/improved/system.ron"),
    ];
    let objects = (0usize..4).prop_flat_map(|n| (0..n).map(object).collect::<Vec<_>>());
    (
        systems,
        objects,
        (0.04..0.1f64, 0.05..2.0f64, 0.0..1.0f64),
        point(),
        prop::collection::vec(step(), 1..6),
        prop_oneof![Just(250.0), Just(500.0), Just(1000.0), Just(2000.0)],
        0.3..3.0f64,
        0u64..1000,
    )
        .prop_map(
            |(system, objects, grasped, start, steps, rate, scaling, seed)| Generated {
                system,
                objects,
                grasped,
                start,
                steps,
                rate,
                scaling,
                seed,
            },
        )
}

fn text(g: &Generated, root: &Path) -> String {
    let mut objects = String::new();
    for (i, (o, mu_k, extra, die)) in g.objects.iter().enumerate() {
        let (mut submodel, shape) = match o {
            Object::Surface { at, size, thickness, normal, yaw } => ("table", format!(
                "Surface(top_centre: ({:.4}, {:.4}, {:.4}), size: ({:.4}, {:.4}), thickness: {thickness:.4}{}, yaw: {yaw:.4})",
                at[0], at[1], at[2], size[0], size[1],
                normal.map_or(String::new(), |n| format!(", normal: ({:.4}, {:.4}, {:.4})", n[0], n[1], n[2]))
            )),
            Object::Block { at, size, pocket, yaw } => ("cavity", format!(
                "CavityBlock(base_centre: ({:.4}, {:.4}, {:.4}), size: ({:.4}, {:.4}, {:.4}), pocket: ({:.4}, {:.4}, {:.4}), yaw: {yaw:.4})",
                at[0], at[1], at[2], size[0], size[1], size[2], pocket[0], pocket[1], pocket[2]
            )),
        };
        submodel = match die {
            0 => "free",
            1 if submodel == "table" => "cavity",
            1 => "table",
            _ => submodel,
        };
        let _ = writeln!(
            objects,
            "            (id: \"object{i}\", submodel: \"{submodel}\", shape: {shape}, friction: (mu_s: {:.3}, mu_k: {mu_k:.3})),",
            mu_k + extra
        );
    }
    let (size, mass, gripper) = g.grasped;
    format!(
        r#"Environment(
    include: ["{root}/{system}", "{root}/environments/rigs/sim.ron"],
    world: (
        objects: [
{objects}        ],
        grasped: (size: {size:.4}, mass: {mass:.4}, gripper_mass: {gripper:.4}),
    ),
    scenario: (
        start: ({:.4}, {:.4}, {:.4}),
        steps: [{}],
    ),
    run: (rate_hz: {}, seed: {}, scaling: {:.3}),
)
"#,
        g.start[0],
        g.start[1],
        g.start[2],
        g.steps.join(", "),
        g.rate,
        g.seed,
        g.scaling,
        root = root.display(),
        system = g.system,
    )
}

/// One generated file through `check`, `build` and two simulated seconds.
fn exercise(
    g: &Generated,
    registry: &RefCell<Registry>,
    dir: &Path,
    accepted: &Cell<u32>,
) -> Result<(), TestCaseError> {
    let registry = &mut *registry.borrow_mut();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = text(g, root);
    let path = dir.join("generated.ron");
    std::fs::write(&path, &text).unwrap();
    let env = match config::load(&path, registry) {
        Ok(env) => env,
        Err(e) => {
            // Refused: a located diagnostic, like every refusal.
            prop_assert!(e.file.is_some() && !e.message.is_empty(), "{}", e.summary());
            if std::env::var_os("MMT_FUZZ_REFUSALS").is_some() {
                eprintln!("refused: {}", e.field.as_deref().unwrap_or("-"));
            }
            return Ok(());
        }
    };
    // `mmt check` also runs every plugin's preflight and the map's fit.
    let problems = registry.preflight(&env);
    if !problems.is_empty() {
        prop_assert!(problems.iter().all(|p| p.contains(": ")), "{problems:?}");
        if std::env::var_os("MMT_FUZZ_REFUSALS").is_some() {
            eprintln!("refused: {}", problems[0].split(':').next().unwrap_or("-"));
        }
        return Ok(());
    }
    accepted.set(accepted.get() + 1);
    let mut run = mmt_framework::runtime::build(&env, registry).map_err(|e| {
        TestCaseError::fail(format!(
            "check accepted what the build refused: {e}\n{text}"
        ))
    })?;
    let ticks = (2.0 * g.rate) as usize;
    let mut bad: Option<String> = None;
    let mut records = 0usize;
    let stop = run.run_virtual(ticks, |r| {
        records += 1;
        let values = [
            r.master.norm(),
            r.virtual_position.norm(),
            r.remote.state.position.norm(),
            r.remote.state.wrench.force.norm(),
            r.rendered.force.norm(),
            r.device.force.norm(),
        ];
        if bad.is_none() && values.iter().any(|v| !v.is_finite()) {
            bad = Some(format!(
                "a non-finite value at t = {:.3} s: {values:?}",
                r.t
            ));
        }
        if bad.is_none() && r.device.force.norm() > DEVICE_LIMIT + 1e-9 {
            bad = Some(format!(
                "{} N sent to the device at t = {:.3} s",
                r.device.force.norm(),
                r.t
            ));
        }
        true
    });
    prop_assert!(stop.is_none(), "a safe stop: {}\n{text}", stop.unwrap());
    prop_assert!(records > 0, "no tick ran\n{text}");
    prop_assert!(bad.is_none(), "{}\n{text}", bad.unwrap());
    Ok(())
}

#[test]
fn whatever_check_accepts_builds_and_runs_sanely() {
    let cases = std::env::var("MMT_FUZZ_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(200);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pipeline_fuzz");
    std::fs::create_dir_all(&dir).unwrap();
    let registry = RefCell::new(mmt_all::registry().unwrap());
    let accepted = Cell::new(0u32);
    // A fixed seed: the same files on every CI run, so that the share the
    // loader accepts is the generator's, not the draw's. Seeds 1-11 accept
    // 53-71 of 200; a random draw in CI accepted 48 and failed the bound
    // below. `MMT_FUZZ_SEED` draws other files.
    let seed: u64 = std::env::var("MMT_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &seed.to_le_bytes().repeat(4));
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = TestRunner::new_with_rng(config, rng);
    let result = runner.run(&generated(), |g| exercise(&g, &registry, &dir, &accepted));
    if let Err(e) = result {
        panic!("{e}");
    }
    let accepted = accepted.get();
    eprintln!("{accepted} of {cases} generated files (seed {seed}) were accepted and ran");
    // The generator aims at the accepted side: a fuzz that only ever hits
    // the loader's refusals would test nothing downstream.
    assert!(
        accepted * 4 >= cases,
        "only {accepted} of {cases} were accepted"
    );
}
