//! The remote site: robot exchange, acceleration estimate (A.1), remote
//! detectors, and the estimation stage with its gating (design §3, §5.3.6).

use super::plan::{Declared, Plan};
use super::safe_stop::{first, first_of, Culprit};
use crate::config::Environment;
use crate::config::Gating;
use crate::estimation::hand_over::EstimateHistory;
use crate::estimation::AccelerationEstimator;
use crate::geometry::Placement;
use crate::plugin::{
    Detector, DetectorInput, EstimateReport, Estimator, Fault, MapObject, Regression, ReportMsg,
    RobotCommand, RobotDriver, Submodel, SubmodelId, MAX_CHANNELS, MAX_PARAMETERS,
};
use crate::record::MAX_ESTIMATES;
use crate::registry::containment::PANICKED;
use crate::registry::Contained;
use crate::signals::{RemoteSample, Vec3};

/// The remote site.
pub struct RemoteSite {
    robot: Contained<dyn RobotDriver>,
    models: Vec<Contained<dyn Submodel>>,
    /// What each submodel declared when it was built.
    declared: Vec<Declared>,
    estimators: Vec<Vec<Contained<dyn Estimator>>>,
    placements: Vec<Placement>,
    /// The map object each submodel's placement was taken from at its last
    /// detection: a learned object's fit is followed as touch refines it.
    placed_on: Vec<Option<crate::plugin::ObjectId>>,
    detectors: Vec<Contained<dyn Detector>>,
    map: Vec<MapObject>,
    /// Learns the map from contact, when the map is learned.
    learner: Option<crate::mapping::MapLearner>,
    /// Where the free submodel's mass `m` is among its parameters (what the
    /// learner takes free space to weigh).
    free_mass: Option<usize>,
    gating: Gating,
    active: SubmodelId,
    acceleration: AccelerationEstimator,
    target: Vec3,
    /// Where the robot was at the last exchange: what it holds in the safe state.
    last_position: Vec3,
    /// Samples each submodel's estimators regressed since their restart.
    samples: Vec<usize>,
    /// Samples an estimate needs since its restart before its parameters are
    /// handed over: one REE window (§5.3.6). A run that starts resting on a
    /// surface is detected there within a few ticks, when the free-space
    /// estimator has fitted the supported object's weight as about 0 kg.
    settle: usize,
    /// The active submodel's fused estimates of the last few hundred ms.
    history: EstimateHistory,
    /// The free submodel.
    free: SubmodelId,
    /// The world axis of each of the free submodel's channels (`x`, `y`, `z`).
    free_axes: [Option<usize>; MAX_CHANNELS],
    /// The free submodel's a-priori error of the last tick ([`DetectorInput::free_residual`]).
    free_residual: Option<Vec3>,
    /// Under `gating: All` with a learned map: the free-space mass last
    /// told the contact submodels as known ([`Self::tell_free_mass`]).
    told_mass: Option<f64>,
}

impl RemoteSite {
    /// The remote site of `env` as `plan` lays it out; `estimators[s]` has
    /// one estimator per channel of submodel `s`.
    pub(crate) fn new(
        robot: Contained<dyn RobotDriver>,
        models: Vec<Contained<dyn Submodel>>,
        estimators: Vec<Vec<Contained<dyn Estimator>>>,
        detectors: Vec<Contained<dyn Detector>>,
        plan: &Plan,
        env: &Environment,
    ) -> Self {
        let (map, declared, start) = (&plan.map, plan.declared.clone(), plan.start);
        let (free_submodel, rate_hz) = (plan.free_submodel, env.run.rate_hz);
        let learner = plan.learner.clone().map(crate::mapping::MapLearner::new);
        // Each submodel regresses in the frame of the map object it is
        // assigned to (the first; a detection places it on the one detected).
        let placements = (0..models.len() as SubmodelId)
            .map(|s| {
                map.iter()
                    .find(|m| m.submodel == s)
                    .map_or(Placement::FREE, |m| Placement {
                        geometry: m.geometry,
                        anchor: start,
                    })
            })
            .collect();
        let mut free_axes = [None; MAX_CHANNELS];
        if let Some(d) = declared.get(free_submodel as usize) {
            for (axis, name) in free_axes.iter_mut().zip(&d.channels) {
                *axis = ["x", "y", "z"].iter().position(|a| a == name);
            }
        }
        let free_mass = declared
            .get(free_submodel as usize)
            .and_then(|d| d.parameters.iter().position(|p| p.name == "m"));
        // The learner's map grows; its room is reserved here.
        let mut map = map.clone();
        if let Some(l) = &learner {
            map.reserve(l.capacity().saturating_sub(map.len()));
        }
        RemoteSite {
            robot,
            estimators,
            placements,
            placed_on: vec![None; models.len()],
            detectors,
            map,
            learner,
            free_mass,
            gating: env.system.gating,
            active: free_submodel,
            acceleration: AccelerationEstimator::new(env.run.acceleration_cutoff_hz, 1.0 / rate_hz),
            target: start,
            last_position: start,
            samples: vec![0; models.len()],
            declared,
            settle: env.run.ree_window,
            history: EstimateHistory::new(rate_hz),
            models,
            free: free_submodel,
            free_axes,
            free_residual: None,
            told_mass: None,
        }
    }

    /// Each placement taken from a learned object takes its fit as it is
    /// now: the first samples of a contact give a surface's normal only
    /// roughly (the push, friction included), and a submodel regressing in
    /// that frame for the rest of the contact splits the weight wrongly
    /// between normal and tangent (a 15° ramp read μ 0.62 for 0.30). An
    /// object merged away keeps its last fit.
    fn follow_map(&mut self) {
        for (p, placed) in self.placements.iter_mut().zip(&self.placed_on) {
            let now = placed.and_then(|o| self.map.iter().find(|m| m.object == o));
            if let Some(m) = now.filter(|m| m.geometry != crate::geometry::Geometry::Free) {
                p.geometry = m.geometry;
            }
        }
    }

    /// Under `gating: All` no detection engages a submodel, so none is
    /// placed by one: with a learned map each contact submodel regresses in
    /// the frame of the learned object of its own where the robot is (a
    /// wall, a turned pocket), and keeps its last placement between
    /// objects. (With a given map it stays on the first object of its own,
    /// as the thesis's reactive system regresses.) Allocates nothing.
    fn place_where_the_robot_is(&mut self) {
        let at = self.last_position;
        for (s, (p, placed)) in (self.placements.iter_mut())
            .zip(self.placed_on.iter_mut())
            .enumerate()
        {
            let here = self.map.iter().find(|m| {
                m.submodel as usize == s && m.geometry.holds(&at, super::local::ADOPT_SLACK)
            });
            if let Some(m) = here {
                p.geometry = m.geometry;
                *placed = Some(m.object);
            }
        }
    }

    /// Under `gating: All` no detection hands the mass over (§5.3.6): a
    /// contact submodel whose regression takes the mass as known (a
    /// surface's normal load, `m g − F·n`) would keep its θ₀ guess. The
    /// learner's free-space mass (settled in free space, held in contact)
    /// is told each submodel that shares the parameter's name whenever it
    /// moves by more than 0.5 %; the estimators keep running.
    fn tell_free_mass(&mut self) {
        let (Some(i), Some(m)) = (
            self.free_mass,
            self.learner.as_ref().and_then(|l| l.free_mass()),
        ) else {
            return;
        };
        if self
            .told_mass
            .is_some_and(|k| (m - k).abs() <= 0.005 * k.abs())
        {
            return;
        }
        self.told_mass = Some(m);
        let free = self.free as usize;
        let name = self.declared[free].parameters[i].name;
        for s in (0..self.models.len()).filter(|&s| s != free) {
            let d = &self.declared[s];
            let Some(j) = d.parameters.iter().position(|p| p.name == name) else {
                continue;
            };
            let mut theta = [0.0; MAX_PARAMETERS];
            let n = d.parameters.len().min(MAX_PARAMETERS);
            theta[..n].copy_from_slice(&d.initial[..n]);
            theta[j] = m;
            self.models[s].call((), |model| model.restart(&theta[..n]));
        }
    }

    /// The first of this site's plugins that panicked, with the message.
    pub fn contained_panic(&self) -> Option<(Culprit, &str)> {
        first(Culprit::Robot, self.robot.panic())
            .or_else(|| first_of(&self.models, Culprit::RemoteSubmodel))
            .or_else(|| {
                (self.estimators.iter().enumerate())
                    .find_map(|(s, per)| first_of(per, |c| Culprit::Estimator(s, c)))
            })
            .or_else(|| first_of(&self.detectors, Culprit::RemoteDetector))
    }

    /// True when the robot driver blocks on its own control clock.
    pub fn robot_paces(&self) -> bool {
        self.robot.read(false, |r| r.paces())
    }

    /// The robot driver's [`RobotDriver::activate`], before the first tick.
    pub fn activate_driver(&mut self) -> Result<(), Fault> {
        self.robot.call(Err(PANICKED), |r| r.activate())
    }

    /// The robot driver's [`RobotDriver::deactivate`], after the last tick;
    /// a driver that panicked before is not called again.
    pub fn deactivate_driver(&mut self) -> Result<(), Fault> {
        if self.robot.panic().is_some() {
            return Ok(());
        }
        self.robot.call(Err(PANICKED), |r| r.deactivate())
    }

    /// Safe state, robot side: hold the last measured position. Returns the
    /// position held, or None if the driver could not take the command.
    pub fn hold(&mut self) -> Option<Vec3> {
        let command = RobotCommand {
            target: self.last_position,
            hold: true,
        };
        self.robot
            .call(Err(PANICKED), |r| r.exchange(&command))
            .ok()
            .map(|s| s.position)
    }

    /// Hands shared parameters (same name) from the active estimator to `to`'s (§5.3.6).
    fn hand_over(&mut self, to: SubmodelId) {
        let from = self.active as usize;
        let to_i = to as usize;
        if from == to_i || to_i >= self.models.len() {
            return;
        }
        // The submodel is engaged here: its regression's anchor p0.
        self.placements[to_i].anchor = self.last_position;
        let mut theta = [0.0; MAX_PARAMETERS];
        let n = self.declared[to_i].parameters.len();
        theta[..n].copy_from_slice(&self.declared[to_i].initial);
        let settled = self.samples.get(from).is_some_and(|&n| n >= self.settle);
        if settled && !self.estimators[from].is_empty() {
            // From before the transition's evidence began (see
            // `hand_over`), or the newest when the history is that short.
            let current = self
                .history
                .before_transition()
                .unwrap_or_else(|| self.fused(from));
            for (i, p) in self.declared[to_i].parameters.iter().enumerate() {
                if let Some(j) = self.declared[from]
                    .parameters
                    .iter()
                    .position(|q| q.name == p.name)
                {
                    theta[i] = current[j];
                }
            }
        }
        for e in self.estimators[to_i].iter_mut() {
            e.call((), |e| e.reset(&theta[..n]));
        }
        self.models[to_i].call((), |m| m.restart(&theta[..n]));
        self.samples[to_i] = 0;
        self.history.clear();
        self.active = to;
    }

    /// One value per parameter of submodel `s` from every channel, each
    /// weighted by its certainty (one channel's value alone can be far off:
    /// the free-space x channel's mass, on a table-to-cavity hand-over).
    fn fused(&self, s: usize) -> [f64; MAX_PARAMETERS] {
        let mut fusion = crate::estimation::Fusion::new();
        for e in &self.estimators[s] {
            e.read((), |e| {
                let mut variance = [f64::NAN; MAX_PARAMETERS];
                for (i, v) in variance.iter_mut().enumerate().take(e.theta().len()) {
                    *v = e.variance(i);
                }
                fusion.add(e.theta(), &variance);
            });
        }
        fusion.theta()
    }

    /// One tick: the latest target (if one arrived) in, the tick's report
    /// out. Its `seq`, `sent` and `command` are 0: the site's link end
    /// (`RemoteEnd`) stamps them when it sends it.
    pub fn tick(&mut self, command: Option<Vec3>) -> Result<ReportMsg, Fault> {
        if let Some(target) = command {
            self.target = target;
        }
        let command = RobotCommand {
            target: self.target,
            hold: false,
        };
        let state = self.robot.call(Err(PANICKED), |r| r.exchange(&command))?;
        self.last_position = state.position;
        let acceleration = self.acceleration.update(&state.velocity);
        let sample = RemoteSample {
            t: state.t,
            position: state.position,
            velocity: state.velocity,
            acceleration,
            wrench: state.wrench,
        };
        if self.learner.is_some() {
            let mass = self
                .free_mass
                .map(|i| self.fused(self.free as usize)[i])
                .filter(|m| m.is_finite() && *m > 0.0);
            if let Some(l) = &mut self.learner {
                if l.observe(&sample, mass) {
                    self.map.clear();
                    self.map.extend_from_slice(l.map());
                    self.follow_map();
                }
            }
            if self.gating == Gating::All {
                self.tell_free_mass();
            }
        }
        if self.gating == Gating::All && self.learner.is_some() {
            self.place_where_the_robot_is();
        }
        let input = DetectorInput {
            t: state.t,
            position: state.position,
            velocity: state.velocity,
            wrench: state.wrench,
            current: Some(self.active),
            map: &self.map,
            free_residual: self.free_residual,
        };
        let detection = super::local::detect(&mut self.detectors, &input);
        if let Some(d) = detection {
            // Several objects may share a submodel (a table and a wall): it
            // regresses in the frame of the one detected.
            let placed = d
                .object
                .and_then(|o| self.map.iter().find(|m| m.object == o));
            if let (Some(m), Some(p)) = (placed, self.placements.get_mut(d.submodel as usize)) {
                p.geometry = m.geometry;
            }
            if let Some(o) = self.placed_on.get_mut(d.submodel as usize) {
                *o = placed.map(|m| m.object);
            }
            if self.gating == Gating::Detected {
                self.hand_over(d.submodel);
            }
        }
        let mut estimates = [None; MAX_ESTIMATES];
        let mut k = 0;
        // Filled axis by axis from the free submodel's errors below.
        let mut residual = [f64::NAN; 3];
        self.free_residual = None;
        // A non-finite sample carries no information and must not reach an estimator.
        if sample.is_finite() {
            let mut rows = [Regression::default(); MAX_CHANNELS];
            for (s, model) in self.models.iter_mut().enumerate() {
                if self.gating == Gating::Detected && s != self.active as usize {
                    continue;
                }
                let channels = self.declared[s].channels.len();
                let n = self.declared[s].parameters.len();
                let rows = &mut rows[..channels];
                let placement = &self.placements[s];
                // After a panic the rows carry nothing (the stop follows).
                let regressed = model.call(false, |m| {
                    m.regress(&sample, placement, rows);
                    true
                });
                if !regressed {
                    rows.fill(Regression::default());
                }
                self.samples[s] = self.samples[s].saturating_add(1);
                for (c, est) in self.estimators[s].iter_mut().enumerate() {
                    // An uninformative row (non-finite y) leaves the estimator as it is.
                    let row = rows[c];
                    let error = if row.y.is_finite() {
                        est.call(0.0, |e| e.update(&row.phi[..n], row.y))
                    } else {
                        f64::NAN
                    };
                    if s == self.active as usize {
                        self.history.error(error);
                    }
                    if s == self.free as usize {
                        if let Some(axis) = self.free_axes[c] {
                            residual[axis] = error;
                        }
                    }
                    let mut theta = [0.0; MAX_PARAMETERS];
                    // Past θ's length 0, so that reports compare equal.
                    let mut variance = [0.0; MAX_PARAMETERS];
                    est.read((), |e| {
                        theta[..n].copy_from_slice(e.theta());
                        for (i, v) in variance.iter_mut().enumerate().take(n) {
                            *v = e.variance(i);
                        }
                    });
                    if k < MAX_ESTIMATES {
                        estimates[k] = Some(EstimateReport {
                            submodel: s as SubmodelId,
                            channel: c as u8,
                            theta,
                            parameters: n as u8,
                            error,
                            variance,
                            regression: row,
                        });
                        k += 1;
                    }
                }
            }
            let residual = Vec3::new(residual[0], residual[1], residual[2]);
            self.free_residual = residual.iter().all(|e| e.is_finite()).then_some(residual);
            if self.history.tick() {
                let theta = self.fused(self.active as usize);
                self.history.snapshot(theta);
            }
        }
        Ok(ReportMsg {
            seq: 0,
            sent: 0.0,
            command: 0,
            state,
            detection,
            estimates,
            truth: (self.robot).read(None, |r| r.simulated().and_then(|s| s.ground_truth())),
            map: self.learner.as_mut().and_then(|l| l.next_update()),
        })
    }
}
