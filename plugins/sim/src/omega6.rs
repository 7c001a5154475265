//! `sim_omega6`: a simulated Force Dimension omega.6 held by a scripted
//! operator (design §6).
//!
//! The handle is a point mass pulled by the operator's hand, an
//! impedance-coupled spring-damper towards where the operator means the
//! handle to be, and pushed by the rendered device force. The operator follows
//! the scenario's plan in slave space through its own copy of the teleoperation
//! map; when the hand would leave the workspace it holds the clutch, brings
//! the handle back past the centre, and lets go (§6.1). Translational only: the
//! omega.6 has no torque feedback.

use crate::operator::Plan;
use mmt_framework::plugin::{
    DeviceLimits, Fault, HapticArgs, HapticDriver, MasterState, ScriptedOperator,
};
use mmt_framework::registry::{Configure, HapticFamily};
use mmt_framework::signals::{Vec3, Wrench};
use mmt_framework::teleop::TeleopMap;
use mmt_framework::world::scenario::Operator;
use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// Config of [`SimOmega6`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[serde(default, deny_unknown_fields)]
#[plugin_config(plays_scenario)]
pub struct SimOmega6Config {
    /// Moving mass of handle and hand.
    #[param(unit = "kg")]
    #[serde(deserialize_with = "check::positive")]
    pub handle_mass: f64,
    /// Translational workspace radius (omega.6: 0.075).
    #[param(unit = "m")]
    #[serde(deserialize_with = "check::positive")]
    pub workspace_radius: f64,
    /// Force limit (omega.6: 12; 50 N is beyond any desktop haptic device).
    #[param(unit = "N", range = "(0, 50]")]
    #[serde(deserialize_with = "device_force")]
    pub max_force: f64,
}

/// A haptic device's force limit: `1e300` sent 4.8e10 N to the simulated
/// hand.
fn device_force<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    check::in_range(d, |v| v > 0.0 && v <= 50.0, "(0, 50] N")
}

impl Default for SimOmega6Config {
    fn default() -> Self {
        SimOmega6Config {
            handle_mass: 0.2,
            workspace_radius: DeviceLimits::OMEGA6.workspace_radius,
            max_force: DeviceLimits::OMEGA6.max_force,
        }
    }
}

/// A clutch re-centring in progress.
#[derive(Clone, Copy, Debug)]
struct Recentre {
    from: Vec3,
    to: Vec3,
    elapsed: f64,
}

/// The simulated master and its scripted operator.
pub struct SimOmega6 {
    limits: DeviceLimits,
    handle_mass: f64,
    operator: Operator,
    plan: Option<Plan>,
    map: TeleopMap,
    position: Vec3,
    velocity: Vec3,
    recentre: Option<Recentre>,
    plan_time: f64,
    t: f64,
    dt: f64,
    clutch_presses: usize,
    step: Option<usize>,
}

impl Configure<HapticFamily> for SimOmega6 {
    type Config = SimOmega6Config;
    fn configure(c: SimOmega6Config, args: &HapticArgs) -> Result<Self, String> {
        let plan = args
            .rig
            .scenario
            .as_ref()
            .map(|s| Plan::compile(s, &args.rig.world))
            .transpose()?;
        let start = args
            .rig
            .scenario
            .as_ref()
            .map_or(Vec3::zeros(), |s| Vec3::from(s.start.value));
        Ok(SimOmega6 {
            limits: DeviceLimits {
                max_force: c.max_force,
                max_torque: 0.0,
                workspace_radius: c.workspace_radius,
            },
            handle_mass: c.handle_mass,
            operator: args
                .rig
                .scenario
                .as_ref()
                .map(|s| s.operator)
                .unwrap_or_default(),
            plan,
            map: TeleopMap::new(args.scaling, Vec3::zeros(), start),
            position: Vec3::zeros(),
            velocity: Vec3::zeros(),
            recentre: None,
            plan_time: 0.0,
            t: 0.0,
            dt: 1.0 / args.rate_hz,
            clutch_presses: 0,
            step: None,
        })
    }
}

impl SimOmega6 {
    /// Duration of the operator's plan, s (0 without a scenario).
    pub fn plan_duration(&self) -> f64 {
        self.plan.as_ref().map_or(0.0, Plan::duration)
    }

    /// How many times the operator has pressed the clutch.
    pub fn clutch_presses(&self) -> usize {
        self.clutch_presses
    }

    /// The scenario step being performed, if any.
    pub fn current_step(&self) -> Option<usize> {
        self.step
    }

    /// Where the hand pulls the handle this tick, and whether the clutch is held.
    fn hand(&mut self) -> (Vec3, bool) {
        if let Some(r) = self.recentre.as_mut() {
            r.elapsed += self.dt;
            let u = (r.elapsed / self.operator.clutch_time).min(1.0);
            let target = r.from + (r.to - r.from) * u;
            if u >= 1.0 {
                self.recentre = None;
            }
            return (target, true);
        }
        let Some(plan) = self.plan.as_mut() else {
            return (self.position, false);
        };
        let (intent, step) = plan.at(self.plan_time + self.dt);
        let target = self.map.master_for(&intent, &self.position);
        if target.norm() > self.operator.clutch_at * self.limits.workspace_radius {
            // Re-centre: bring the handle back past the centre, away from the limit.
            self.recentre = Some(Recentre {
                from: self.position,
                to: -target * 0.5,
                elapsed: 0.0,
            });
            self.clutch_presses += 1;
            return (self.position, true);
        }
        self.plan_time += self.dt;
        self.step = step;
        (target, false)
    }
}

/// The scripted operator's plan: the session ends when the plan has run and
/// no re-centring is under way. Without a scenario the device never ends.
impl ScriptedOperator for SimOmega6 {
    fn session_length(&self) -> Option<f64> {
        self.plan.as_ref().map(Plan::duration)
    }
    fn finished(&self) -> bool {
        self.plan.is_some() && self.plan_time >= self.plan_duration() && self.recentre.is_none()
    }
}

impl HapticDriver for SimOmega6 {
    fn limits(&self) -> DeviceLimits {
        self.limits
    }

    fn scripted(&self) -> Option<&dyn ScriptedOperator> {
        Some(self)
    }

    fn exchange(&mut self, device_force: &Wrench) -> Result<MasterState, Fault> {
        let force = self.limits.clamp(device_force).force;
        let (hand, clutch) = self.hand();
        let pull = (hand - self.position) * self.operator.hand_stiffness
            - self.velocity * self.operator.hand_damping;
        self.velocity += (pull + force) * (self.dt / self.handle_mass);
        self.position += self.velocity * self.dt;
        // The mechanical workspace limit: a hard stop.
        let r = self.position.norm();
        if r > self.limits.workspace_radius {
            let n = self.position / r;
            self.position = n * self.limits.workspace_radius;
            let outward = self.velocity.dot(&n);
            if outward > 0.0 {
                self.velocity -= n * outward;
            }
        }
        self.t += self.dt;
        let state = MasterState {
            t: self.t,
            position: self.position,
            velocity: self.velocity,
            orientation: Vec3::zeros(),
            clutch,
        };
        self.map.update(&state);
        Ok(state)
    }
}

mmt_framework::register_plugin!(
    HapticFamily,
    "sim_omega6",
    SimOmega6,
    "simulated omega.6 (75 mm workspace, 12 N, clutch) held by the scenario's scripted operator"
);
