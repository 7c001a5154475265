//! The local site: master exchange, clutch and teleoperation map, local
//! detectors, the policy, and the local model's rendering, clamped to the
//! device (design §3, §5.3.2).

use super::plan::Plan;
use super::safe_stop::{first, first_of, Culprit};
use crate::config::Environment;
use crate::estimation::AccelerationEstimator;
use crate::geometry::{Geometry, Placement};
use crate::plugin::{
    Belief, Detection, Detector, DetectorInput, DeviceLimits, EstimateReport, Fault, HapticDriver,
    MapObject, MasterState, PolicyInput, Selection, Submodel, SwitchMode, SwitchingPolicy,
};
use crate::registry::containment::PANICKED;
use crate::registry::Contained;
use crate::rendering::{Coupling, ForceRateLimiter, Proxy, ProxyLoad};
use crate::signals::{device_force_from_interaction, MasterMotion, Vec3, Wrench};
use crate::teleop::TeleopMap;

/// How the local site renders, resolved at build time from
/// `system.rendering` (design §10, [`crate::rendering`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalRendering {
    /// The proxy's coupling (the remote impedance), or `None` to render
    /// directly (the thesis).
    pub proxy: Option<Coupling>,
    /// Gripper mass the proxy moves with the object, kg.
    pub gripper_mass: f64,
    /// Bound of the device force's rate, N/s (`None`: unbounded).
    pub max_force_rate: Option<f64>,
}

/// What `detectors` detect in `input`: each observes it, the first
/// detection wins.
pub(super) fn detect(
    detectors: &mut [Contained<dyn Detector>],
    input: &DetectorInput,
) -> Option<Detection> {
    (detectors.iter_mut()).fold(None, |first, d| {
        let found = d.call(None, |d| d.observe(input));
        first.or(found)
    })
}

/// Most estimate reports one local tick hands the policy.
const MAX_INCOMING: usize = 64;

/// What one local tick produced.
#[derive(Clone, Copy, Debug)]
pub struct LocalTick {
    /// Master state.
    pub master: MasterState,
    /// Target sent to the slave, if any (none while clutched).
    pub command: Option<Vec3>,
    /// Sequence number the link end gave that target, 0 when none was
    /// sent (the site leaves it 0; `LocalEnd` stamps it).
    pub command_seq: u64,
    /// Virtual position.
    pub virtual_position: Vec3,
    /// Rendered interaction wrench.
    pub rendered: Wrench,
    /// Device wrench for the next exchange.
    pub device: Wrench,
    /// Local detection, if any.
    pub detection: Option<Detection>,
    /// True when the policy switched or updated this tick.
    pub switched: bool,
    /// The selection in force.
    pub selection: Option<Selection>,
    /// Each submodel's probability as the policy holds it
    /// ([`SwitchingPolicy::belief`]).
    pub belief: Belief,
}

/// The local site.
pub struct LocalSite {
    haptic: Contained<dyn HapticDriver>,
    limits: DeviceLimits,
    models: Vec<Contained<dyn Submodel>>,
    /// Each submodel's number of parameters, read when it was built.
    parameters: Vec<usize>,
    detectors: Vec<Contained<dyn Detector>>,
    policy: Contained<dyn SwitchingPolicy>,
    map: Vec<MapObject>,
    /// Every object id the map can hold is below this (a learned map's
    /// room, reserved).
    map_capacity: usize,
    /// True when the map is learned from touch: a policy's selection left
    /// in free space is then placed on it ([`placed`]).
    learns_map: bool,
    teleop: TeleopMap,
    acceleration: AccelerationEstimator,
    selection: Option<Selection>,
    /// The robot's position in the newest report received.
    robot: Option<Vec3>,
    device: Wrench,
    scaling: f64,
    proxy: Option<Proxy>,
    limiter: ForceRateLimiter,
}

impl LocalSite {
    /// The local site of `env` as `plan` lays it out.
    pub(crate) fn new(
        haptic: Contained<dyn HapticDriver>,
        models: Vec<Contained<dyn Submodel>>,
        detectors: Vec<Contained<dyn Detector>>,
        policy: Contained<dyn SwitchingPolicy>,
        plan: &Plan,
        env: &Environment,
        rendering: LocalRendering,
    ) -> Self {
        let (dt, start, scaling) = (1.0 / env.run.rate_hz, plan.start, env.run.scaling);
        let mut map = plan.map.clone();
        map.reserve(plan.map_capacity.saturating_sub(map.len()));
        LocalSite {
            limits: haptic.read(DeviceLimits::NONE, |h| h.limits()),
            haptic,
            parameters: plan.declared.iter().map(|d| d.parameters.len()).collect(),
            models,
            detectors,
            policy,
            map,
            map_capacity: plan.map_capacity,
            learns_map: plan.learner.is_some(),
            teleop: TeleopMap::new(scaling, Vec3::zeros(), start),
            acceleration: AccelerationEstimator::new(env.run.acceleration_cutoff_hz, dt),
            selection: None,
            robot: None,
            device: Wrench::ZERO,
            scaling,
            proxy: rendering
                .proxy
                .map(|c| Proxy::new(start, c, rendering.gripper_mass, dt)),
            limiter: ForceRateLimiter::new(rendering.max_force_rate, dt),
        }
    }

    /// One object of a learned map, as a report delivered it
    /// ([`crate::mapping::apply_update`]). The selection on that object
    /// renders it as it is now ([`follows`]): touch grows a learned surface
    /// as the object slides on, and a placement kept from the switch would
    /// end the surface where the first strokes did, under a proxy that
    /// slides on past it (into free space while the robot still presses).
    pub fn update_map(&mut self, update: &MapObject) {
        let before = self
            .map
            .iter()
            .find(|m| m.object == update.object)
            .map(|m| m.geometry);
        crate::mapping::apply_update(&mut self.map, update, self.map_capacity);
        let at = self.teleop.target();
        if let Some(sel) = self.selection.as_mut() {
            if follows(sel, before, update, &at) {
                sel.placement.geometry = update.geometry;
            }
        }
    }

    /// The map as this site knows it now.
    pub fn map(&self) -> &[MapObject] {
        &self.map
    }

    /// True when a scripted operator has finished.
    pub fn finished(&self) -> bool {
        self.haptic
            .read(true, |h| h.scripted().is_some_and(|s| s.finished()))
    }

    /// How long the haptic driver's scripted session lasts, s, if it knows.
    pub fn session_length(&self) -> Option<f64> {
        self.haptic
            .read(None, |h| h.scripted().and_then(|s| s.session_length()))
    }

    /// The first of this site's plugins that panicked, with the message.
    pub fn contained_panic(&self) -> Option<(Culprit, &str)> {
        first(Culprit::Haptic, self.haptic.panic())
            .or_else(|| first_of(&self.models, Culprit::LocalSubmodel))
            .or_else(|| first_of(&self.detectors, Culprit::LocalDetector))
            .or_else(|| first(Culprit::Policy, self.policy.panic()))
    }

    /// The haptic driver's [`HapticDriver::activate`], before the first tick.
    pub fn activate_driver(&mut self) -> Result<(), Fault> {
        self.haptic.call(Err(PANICKED), |h| h.activate())
    }

    /// The haptic driver's [`HapticDriver::deactivate`], after the last tick;
    /// a driver that panicked before is not called again.
    pub fn deactivate_driver(&mut self) -> Result<(), Fault> {
        if self.haptic.panic().is_some() {
            return Ok(());
        }
        self.haptic.call(Err(PANICKED), |h| h.deactivate())
    }

    /// Safe state, master side: one exchange with zero force, and zero from
    /// then on. False if the driver could not take it (it is the one that failed).
    pub fn zero_master(&mut self) -> bool {
        self.device = Wrench::ZERO;
        self.limiter.reset();
        self.haptic
            .call(Err(PANICKED), |h| h.exchange(&Wrench::ZERO))
            .is_ok()
    }

    /// The interaction wrench the local model renders this tick for the
    /// virtual `motion`: zero before any selection. While the clutch is held
    /// (§6.1) the model keeps rendering at the frozen virtual position, as
    /// the remote robot keeps holding its target and its F/T keeps
    /// measuring; only the device gets zero (see [`Self::tick`]), so the
    /// report scores the model, not the operator's clutch. With a proxy, the
    /// proxy is integrated every tick, so that the force on release is the
    /// one the remote F/T then measures.
    fn render(&mut self, motion: &MasterMotion) -> Wrench {
        let selected = self.selection.and_then(|sel| {
            let model = self.models.get_mut(sel.submodel as usize)?;
            Some((sel, model, self.parameters[sel.submodel as usize]))
        });
        let direct = |(sel, model, n): (Selection, &mut Contained<dyn Submodel>, usize)| {
            model.call(Wrench::ZERO, |m| {
                m.render(motion, &sel.placement, &sel.theta[..n])
            })
        };
        let Some(proxy) = self.proxy.as_mut() else {
            return selected.map_or(Wrench::ZERO, direct);
        };
        let step = proxy.step(motion.position);
        // Also after a panic: free space with the mass unknown, so the
        // proxy renders only the gripper's inertia until the safe stop.
        let free = ProxyLoad::free(0.0);
        let load = match selected {
            Some((sel, model, n)) => {
                let theta = &sel.theta[..n];
                match model.call(Some(free), |m| m.environment(&step, &sel.placement, theta)) {
                    Some(load) => load,
                    // A submodel without a proxy model renders directly;
                    // the proxy follows the hand meanwhile.
                    None => {
                        proxy.advance(&step, free);
                        return direct((sel, model, n));
                    }
                }
            }
            None => free,
        };
        let force = proxy.advance(&step, load);
        match self.selection {
            Some(_) => Wrench {
                force,
                torque: Vec3::zeros(),
            },
            None => Wrench::ZERO,
        }
    }

    /// One tick with the remote reports (estimates, detections, the newest
    /// robot position) that arrived.
    pub fn tick(
        &mut self,
        t: f64,
        estimates: &[EstimateReport],
        remote: &[Detection],
        robot: Option<Vec3>,
    ) -> Result<LocalTick, Fault> {
        if robot.is_some() {
            self.robot = robot;
        }
        let device = self.device;
        let master = self.haptic.call(Err(PANICKED), |h| h.exchange(&device))?;
        let command = self.teleop.update(&master);
        let position = self.teleop.target();
        let velocity = if master.clutch {
            Vec3::zeros()
        } else {
            master.velocity * self.scaling
        };
        let acceleration = self.acceleration.update(&velocity);
        // With a proxy the local detectors watch the modelled object, not
        // the hand: the object stays in a pocket (or on a table) until the
        // proxy leaves it, however far the virtual position leads.
        let (watched, watched_velocity) = match &self.proxy {
            Some(p) => (p.position(), p.velocity()),
            None => (position, velocity),
        };
        let input = DetectorInput {
            t,
            position: watched,
            velocity: watched_velocity,
            wrench: Wrench::ZERO,
            current: self.selection.map(|s| s.submodel),
            map: &self.map,
            free_residual: None,
        };
        let detection = detect(&mut self.detectors, &input);
        let n = estimates.len().min(MAX_INCOMING);
        let local = detection.as_slice();
        let input = PolicyInput {
            t,
            local,
            remote,
            estimates: &estimates[..n],
            position,
            robot: self.robot,
            map: &self.map,
        };
        let decided = self.policy.call(None, |p| p.decide(&input));
        if let Some(mut s) = decided {
            // A given map is the policy's to use (the thesis's reactive
            // system renders a table where it switched, map or not).
            if self.learns_map {
                let at = [Some(watched), self.robot];
                s.placement = placed(&s, self.selection.as_ref(), &self.map, at);
            }
            self.selection = Some(s);
        }
        let belief = self
            .policy
            .read(Belief::default(), |p| Belief::of(p.belief()));
        let motion = MasterMotion {
            position,
            velocity,
            acceleration,
            ..Default::default()
        };
        let rendered = self.render(&motion);
        // A non-finite rendering never reaches the hand; the clamp bounds it,
        // and the limiter moves toward it at the declared rate (inside the
        // device's force ball, since both ends are). A held clutch decouples
        // the hand: the device is asked for zero.
        let requested = if master.clutch {
            Wrench::ZERO
        } else {
            self.limits.clamp(&device_force_from_interaction(rendered))
        };
        self.device = self.limiter.limit(&requested);
        Ok(LocalTick {
            master,
            command,
            command_seq: 0,
            virtual_position: position,
            rendered,
            device: self.device,
            detection,
            switched: decided.is_some(),
            selection: self.selection,
            belief,
        })
    }
}

/// How far around a map object the object may be for a selection placed
/// in free space to take it as its own, m: a learned object is where the
/// robot touched it, a few millimetres from the local model's position
/// (the impedance's lag).
pub(super) const ADOPT_SLACK: f64 = 0.01;

/// Where a selection its policy made is placed. A contact submodel the
/// policy left in free space (`Geometry::Free`: a policy with no map of its
/// own, or one that switched before the map held the object) is placed on
/// the map object of its submodel where the object is (`at`: the local
/// model's object, and the robot, where touch learned it). A refinement
/// that finds none keeps the placement in force (`current`): it updates
/// parameters, not geometry. Any other selection is placed as it says.
fn placed(
    sel: &Selection,
    current: Option<&Selection>,
    map: &[MapObject],
    at: [Option<Vec3>; 2],
) -> Placement {
    if sel.placement.geometry != Geometry::Free {
        return sel.placement;
    }
    let here = |m: &&MapObject| {
        m.submodel == sel.submodel
            && at
                .iter()
                .flatten()
                .any(|p| m.geometry.holds(p, ADOPT_SLACK))
    };
    if let Some(m) = map.iter().find(here) {
        return Placement {
            geometry: m.geometry,
            ..sel.placement
        };
    }
    match current {
        Some(c)
            if sel.mode == SwitchMode::Update
                && c.submodel == sel.submodel
                && c.placement.geometry != Geometry::Free =>
        {
            c.placement
        }
        _ => sel.placement,
    }
}

/// True when `sel` should render `update` from now on: it was placed on
/// that object as the map had it (`before`), or it was placed in free
/// space because the map did not hold the object yet (the local site
/// switched on the remote site's detection of a contact it is still
/// learning) and the object, of the selected submodel, is where the local
/// model is (`at`). An object removed (merged into another) is not
/// followed: the selection keeps its last geometry.
fn follows(sel: &Selection, before: Option<Geometry>, update: &MapObject, at: &Vec3) -> bool {
    if sel.submodel != update.submodel || update.geometry == Geometry::Free {
        return false;
    }
    match (before, sel.placement.geometry) {
        (Some(b), placed) => placed == b,
        (None, Geometry::Free) => update.geometry.holds(at, ADOPT_SLACK),
        (None, _) => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Cavity, Plane};
    use crate::plugin::{ObjectId, SubmodelId};
    use crate::signals::Vec2;

    fn selection(submodel: SubmodelId, geometry: Geometry) -> Selection {
        Selection {
            submodel,
            theta: [0.0; crate::plugin::MAX_PARAMETERS],
            placement: Placement {
                geometry,
                anchor: Vec3::zeros(),
            },
            mode: SwitchMode::Detection,
        }
    }

    fn table(half_x: f64) -> Geometry {
        Geometry::Plane(Plane::horizontal(
            Vec3::new(0.3, 0.0, 0.04),
            Vec2::new(half_x, 0.1),
        ))
    }

    fn pocket(centre: Vec2) -> Geometry {
        Geometry::Cavity(Cavity {
            centre,
            clearance: Vec2::new(0.001, 0.001),
            top: 0.13,
            floor: 0.11,
            yaw: 0.0,
        })
    }

    fn update(object: ObjectId, submodel: SubmodelId, geometry: Geometry) -> MapObject {
        MapObject {
            object,
            submodel,
            geometry,
        }
    }

    #[test]
    fn a_selection_follows_the_object_it_was_placed_on_as_it_grows() {
        let sel = selection(1, table(0.05));
        let grown = update(0, 1, table(0.15));
        let at = Vec3::new(0.3, 0.0, 0.035);
        assert!(follows(&sel, Some(table(0.05)), &grown, &at));
        // Another object of the same kind, or another submodel's: not its own.
        assert!(!follows(&sel, Some(table(0.07)), &grown, &at));
        assert!(!follows(
            &selection(2, table(0.05)),
            Some(table(0.05)),
            &grown,
            &at
        ));
        // Removed (merged into another): the last geometry stays.
        assert!(!follows(
            &sel,
            Some(table(0.05)),
            &update(0, 1, Geometry::Free),
            &at
        ));
    }

    #[test]
    fn a_contact_selection_left_in_free_space_is_placed_on_the_object_where_it_is() {
        let map = [
            update(0, 1, table(0.1)),
            update(1, 2, pocket(Vec2::new(0.55, 0.2))),
        ];
        let on_table = Some(Vec3::new(0.31, 0.0, 0.042));
        let in_pocket = Some(Vec3::new(0.551, 0.2, 0.12));
        let free_table = selection(1, Geometry::Free);
        // On the table, by the local model or by the robot.
        assert_eq!(
            placed(&free_table, None, &map, [on_table, None]).geometry,
            table(0.1)
        );
        assert_eq!(
            placed(&free_table, None, &map, [None, on_table]).geometry,
            table(0.1)
        );
        // The table submodel is not placed on the pocket, nor where no object is.
        assert_eq!(
            placed(&free_table, None, &map, [in_pocket, None]).geometry,
            Geometry::Free
        );
        let above = Some(Vec3::new(0.31, 0.0, 0.08));
        assert_eq!(
            placed(&free_table, None, &map, [above, None]).geometry,
            Geometry::Free
        );
        let free_cavity = selection(2, Geometry::Free);
        assert_eq!(
            placed(&free_cavity, None, &map, [in_pocket, None]).geometry,
            pocket(Vec2::new(0.55, 0.2))
        );
        // A selection the policy placed is placed as it says.
        let given = selection(1, table(0.05));
        assert_eq!(
            placed(&given, None, &map, [on_table, None]),
            given.placement
        );
        // A refinement that finds no object keeps the placement in force;
        // a switch there does not.
        let mut refine = selection(1, Geometry::Free);
        refine.mode = SwitchMode::Update;
        let current = selection(1, table(0.05));
        assert_eq!(
            placed(&refine, Some(&current), &map, [above, None]),
            current.placement
        );
        let switch = selection(1, Geometry::Free);
        assert_eq!(
            placed(&switch, Some(&current), &map, [above, None]).geometry,
            Geometry::Free
        );
    }

    #[test]
    fn a_selection_placed_before_the_map_held_its_object_takes_the_one_where_it_is() {
        let sel = selection(2, Geometry::Free);
        let here = Vec2::new(0.55, 0.2);
        let inside = Vec3::new(0.551, 0.2, 0.12);
        assert!(follows(&sel, None, &update(1, 2, pocket(here)), &inside));
        // A pocket learned elsewhere (another pocket's first touch).
        let there = Vec2::new(0.35, 0.2);
        assert!(!follows(&sel, None, &update(1, 2, pocket(there)), &inside));
        // Above the pocket's upper limit: not in it.
        let above = Vec3::new(0.551, 0.2, 0.2);
        assert!(!follows(&sel, None, &update(1, 2, pocket(here)), &above));
        // A free-space selection that is the free submodel's is never placed.
        assert!(!follows(
            &selection(0, Geometry::Free),
            None,
            &update(1, 2, pocket(here)),
            &inside
        ));
    }
}
