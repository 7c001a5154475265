//! Containment of plugin panics.
//!
//! Every factory, compiled in or in a shared object, puts the plugin it
//! builds inside one of these wrappers before handing it to the host. Each
//! wrapper method runs the plugin's method under `catch_unwind`; a panic is
//! caught, its message kept, and from then on the plugin is never called
//! again: the wrapper answers with a neutral value (zero wrench, no
//! detection, no selection, a driver fault) and reports the message through
//! the family trait's `contained_panic`. The runtime reads that after each
//! tick and puts the rig in its safe state ([`crate::runtime::SafeStop`]).
//!
//! Why the wrapper and not a `catch_unwind` in the executor: a panic raised
//! in a shared object unwinds with that object's own copy of std, and the
//! host's `catch_unwind` treats it as a foreign exception and aborts. The
//! wrapper's code is instantiated by the factory, so for a shared object it
//! lives (and catches) inside the shared object. Catching costs nothing
//! until something panics, and nothing here allocates on the tick path.
//!
//! Metadata the runtime slices by (parameters, channels, θ₀, θ's length) is
//! copied at construction, so a failed plugin cannot make the host index out
//! of bounds.

use crate::geometry::Placement;
use crate::plugin::Detector;
use crate::plugin::{
    CommandMsg, Detection, DetectorInput, DeviceLimits, Estimator, Fault, FaultKind, GroundTruth,
    HapticDriver, Link, LinkStats, LocalLink, MasterState, OpenEnds, ParameterSpec, PeerStatus,
    PolicyInput, Regression, RemoteLink, ReportMsg, RobotCommand, RobotDriver, RobotState,
    Selection, Site, Submodel, SwitchingPolicy, MAX_PARAMETERS,
};
use crate::rendering::{ProxyLoad, ProxyStep};
use crate::signals::{MasterMotion, RemoteSample, Wrench};
use std::cell::OnceCell;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The fault a driver or link reports once it has panicked.
pub const PANICKED: Fault = Fault::new(FaultKind::Panicked, "the plugin panicked");

/// Runs `f` unless the plugin already failed; a panic is caught and its
/// message kept in `panic`.
fn guarded<R>(panic: &OnceCell<String>, f: impl FnOnce() -> R) -> Option<R> {
    if panic.get().is_some() {
        return None;
    }
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => Some(r),
        Err(payload) => {
            let _ = panic.set(super::library::panic_text(payload.as_ref()));
            None
        }
    }
}

/// Builds a plugin under `catch_unwind` (a panicking constructor becomes an
/// error) and contains the result. Called by every factory's `build`.
pub fn build_contained<F: super::Family>(
    build: impl FnOnce() -> Result<Box<F::Object>, String>,
) -> Result<Box<F::Object>, String> {
    match catch_unwind(AssertUnwindSafe(build)) {
        Ok(Ok(plugin)) => F::contain(plugin),
        Ok(Err(e)) => Err(e),
        Err(payload) => Err(format!(
            "it panicked while being built: {}",
            super::library::panic_text(payload.as_ref())
        )),
    }
}

/// A contained submodel.
pub struct ContainedSubmodel {
    inner: Box<dyn Submodel>,
    parameters: Vec<ParameterSpec>,
    channels: Vec<&'static str>,
    initial: Vec<f64>,
    panic: OnceCell<String>,
}

impl ContainedSubmodel {
    /// Wraps `inner`, copying its metadata (a panic there is an error).
    pub fn new(inner: Box<dyn Submodel>) -> Result<Self, String> {
        let panic = OnceCell::new();
        let meta = guarded(&panic, || {
            (
                inner.parameters().to_vec(),
                inner.channels().to_vec(),
                inner.initial_parameters().to_vec(),
            )
        });
        let (parameters, channels, initial) = meta.ok_or_else(|| {
            format!(
                "it panicked describing itself: {}",
                panic.get().map_or("", |s| s.as_str())
            )
        })?;
        if parameters.len() > MAX_PARAMETERS || initial.len() != parameters.len() {
            return Err(format!(
                "it declares {} parameters and {} initial values (at most {MAX_PARAMETERS}, and as many values as parameters)",
                parameters.len(),
                initial.len()
            ));
        }
        if let Some(p) = parameters
            .iter()
            .find(|p| p.min.is_nan() || p.max.is_nan() || p.min > p.max)
        {
            return Err(format!(
                "its parameter `{}` declares the range [{}, {}], which holds no value",
                p.name, p.min, p.max
            ));
        }
        if channels.len() > crate::plugin::MAX_CHANNELS {
            return Err(format!(
                "it declares {} channels, at most {} are allowed",
                channels.len(),
                crate::plugin::MAX_CHANNELS
            ));
        }
        Ok(ContainedSubmodel {
            inner,
            parameters,
            channels,
            initial,
            panic: OnceCell::new(),
        })
    }
}

impl Submodel for ContainedSubmodel {
    fn parameters(&self) -> &[ParameterSpec] {
        &self.parameters
    }
    fn channels(&self) -> &[&'static str] {
        &self.channels
    }
    fn initial_parameters(&self) -> &[f64] {
        &self.initial
    }
    fn regress(&mut self, sample: &RemoteSample, placement: &Placement, rows: &mut [Regression]) {
        let inner = &mut self.inner;
        if guarded(&self.panic, || inner.regress(sample, placement, rows)).is_none() {
            rows.fill(Regression::default());
        }
    }
    fn restart(&mut self, theta0: &[f64]) {
        let inner = &mut self.inner;
        let _ = guarded(&self.panic, || inner.restart(theta0));
    }
    fn render(&mut self, motion: &MasterMotion, placement: &Placement, theta: &[f64]) -> Wrench {
        let inner = &mut self.inner;
        guarded(&self.panic, || inner.render(motion, placement, theta)).unwrap_or(Wrench::ZERO)
    }
    fn environment(
        &mut self,
        step: &ProxyStep,
        placement: &Placement,
        theta: &[f64],
    ) -> Option<ProxyLoad> {
        let inner = &mut self.inner;
        // After a panic: free space with the last mass unknown, so the proxy
        // renders only the gripper's inertia until the safe stop.
        guarded(&self.panic, || inner.environment(step, placement, theta))
            .unwrap_or(Some(ProxyLoad::free(0.0)))
    }
    fn fits(&self, geometry: &crate::geometry::Geometry) -> bool {
        let inner = &self.inner;
        guarded(&self.panic, || inner.fits(geometry)).unwrap_or(true)
    }
    fn contained_panic(&self) -> Option<&str> {
        self.panic.get().map(String::as_str)
    }
}

/// A contained estimator; after a panic it keeps answering its last θ.
pub struct ContainedEstimator {
    inner: Box<dyn Estimator>,
    theta: [f64; MAX_PARAMETERS],
    len: usize,
    panic: OnceCell<String>,
}

impl ContainedEstimator {
    /// Wraps `inner`.
    pub fn new(inner: Box<dyn Estimator>) -> Self {
        ContainedEstimator {
            inner,
            theta: [0.0; MAX_PARAMETERS],
            len: 0,
            panic: OnceCell::new(),
        }
    }

    fn keep_theta(&mut self) {
        let inner = &self.inner;
        if let Some(t) = guarded(&self.panic, || {
            let t = inner.theta();
            let mut copy = [0.0; MAX_PARAMETERS];
            let n = t.len().min(MAX_PARAMETERS);
            copy[..n].copy_from_slice(&t[..n]);
            (copy, n)
        }) {
            (self.theta, self.len) = t;
        }
    }
}

impl Estimator for ContainedEstimator {
    fn reset(&mut self, theta0: &[f64]) {
        let inner = &mut self.inner;
        guarded(&self.panic, || inner.reset(theta0));
        self.keep_theta();
        // Before the first successful answer θ₀ stands in for it.
        if self.len == 0 {
            let n = theta0.len().min(MAX_PARAMETERS);
            self.theta[..n].copy_from_slice(&theta0[..n]);
            self.len = n;
        }
    }
    fn update(&mut self, phi: &[f64], y: f64) -> f64 {
        let inner = &mut self.inner;
        let e = guarded(&self.panic, || inner.update(phi, y)).unwrap_or(0.0);
        self.keep_theta();
        e
    }
    fn theta(&self) -> &[f64] {
        &self.theta[..self.len]
    }
    fn covariance_trace(&self) -> f64 {
        let inner = &self.inner;
        guarded(&self.panic, || inner.covariance_trace()).unwrap_or(f64::NAN)
    }
    fn variance(&self, i: usize) -> f64 {
        let inner = &self.inner;
        guarded(&self.panic, || inner.variance(i)).unwrap_or(f64::NAN)
    }
    fn contained_panic(&self) -> Option<&str> {
        self.panic.get().map(String::as_str)
    }
}

/// A contained detector; after a panic it detects nothing.
pub struct ContainedDetector {
    inner: Box<dyn Detector>,
    site: Site,
    panic: OnceCell<String>,
}

impl ContainedDetector {
    /// Wraps `inner`, reading its site once.
    pub fn new(inner: Box<dyn Detector>) -> Result<Self, String> {
        let panic = OnceCell::new();
        let site = guarded(&panic, || inner.site()).ok_or_else(|| {
            format!(
                "it panicked naming its site: {}",
                panic.get().map_or("", |s| s.as_str())
            )
        })?;
        Ok(ContainedDetector {
            inner,
            site,
            panic: OnceCell::new(),
        })
    }
}

impl Detector for ContainedDetector {
    fn site(&self) -> Site {
        self.site
    }
    fn observe(&mut self, input: &DetectorInput<'_>) -> Option<Detection> {
        let inner = &mut self.inner;
        guarded(&self.panic, || inner.observe(input)).flatten()
    }
    fn contained_panic(&self) -> Option<&str> {
        self.panic.get().map(String::as_str)
    }
}

/// A contained switching policy; after a panic it selects nothing new.
pub struct ContainedPolicy {
    inner: Box<dyn SwitchingPolicy>,
    panic: OnceCell<String>,
}

impl ContainedPolicy {
    /// Wraps `inner`.
    pub fn new(inner: Box<dyn SwitchingPolicy>) -> Self {
        ContainedPolicy {
            inner,
            panic: OnceCell::new(),
        }
    }
}

impl SwitchingPolicy for ContainedPolicy {
    fn decide(&mut self, input: &PolicyInput<'_>) -> Option<Selection> {
        let inner = &mut self.inner;
        guarded(&self.panic, || inner.decide(input)).flatten()
    }
    fn contained_panic(&self) -> Option<&str> {
        self.panic.get().map(String::as_str)
    }
}

/// Drops a driver whose plugin panicked, so that it releases its device
/// now (a hardware driver zeroes forces and closes in its `Drop`), not at
/// the end of the run. A panic in that drop is swallowed: there is nothing
/// left to do with the device.
fn release<T: ?Sized>(slot: &mut Option<Box<T>>) {
    if let Some(driver) = slot.take() {
        let _ = catch_unwind(AssertUnwindSafe(move || drop(driver)));
    }
}

/// A contained haptic driver; after a panic it is dropped (releasing the
/// device) and every exchange is a fault.
pub struct ContainedHaptic {
    inner: Option<Box<dyn HapticDriver>>,
    limits: DeviceLimits,
    panic: OnceCell<String>,
}

impl ContainedHaptic {
    /// Wraps `inner`, reading its limits once.
    pub fn new(inner: Box<dyn HapticDriver>) -> Result<Self, String> {
        let panic = OnceCell::new();
        let limits = guarded(&panic, || inner.limits()).ok_or_else(|| {
            format!(
                "it panicked stating its limits: {}",
                panic.get().map_or("", |s| s.as_str())
            )
        })?;
        Ok(ContainedHaptic {
            inner: Some(inner),
            limits,
            panic: OnceCell::new(),
        })
    }
}

impl HapticDriver for ContainedHaptic {
    fn limits(&self) -> DeviceLimits {
        self.limits
    }
    fn exchange(&mut self, device_force: &Wrench) -> Result<MasterState, Fault> {
        let Some(inner) = self.inner.as_mut() else {
            return Err(PANICKED);
        };
        let out = guarded(&self.panic, || inner.exchange(device_force)).unwrap_or(Err(PANICKED));
        if self.panic.get().is_some() {
            release(&mut self.inner);
        }
        out
    }
    fn finished(&self) -> bool {
        let Some(inner) = self.inner.as_ref() else {
            return true;
        };
        guarded(&self.panic, || inner.finished()).unwrap_or(true)
    }
    fn fault_detail(&self) -> Option<&str> {
        let inner = self.inner.as_ref()?;
        guarded(&self.panic, || inner.fault_detail()).flatten()
    }
    fn contained_panic(&self) -> Option<&str> {
        self.panic.get().map(String::as_str)
    }
}

/// A contained robot driver; after a panic it is dropped (releasing the
/// robot) and every exchange is a fault.
pub struct ContainedRobot {
    inner: Option<Box<dyn RobotDriver>>,
    panic: OnceCell<String>,
}

impl ContainedRobot {
    /// Wraps `inner`.
    pub fn new(inner: Box<dyn RobotDriver>) -> Self {
        ContainedRobot {
            inner: Some(inner),
            panic: OnceCell::new(),
        }
    }
}

impl RobotDriver for ContainedRobot {
    fn exchange(&mut self, command: &RobotCommand) -> Result<RobotState, Fault> {
        let Some(inner) = self.inner.as_mut() else {
            return Err(PANICKED);
        };
        let out = guarded(&self.panic, || inner.exchange(command)).unwrap_or(Err(PANICKED));
        if self.panic.get().is_some() {
            release(&mut self.inner);
        }
        out
    }
    fn ground_truth(&self) -> Option<GroundTruth> {
        let inner = self.inner.as_ref()?;
        guarded(&self.panic, || inner.ground_truth()).flatten()
    }
    fn paces(&self) -> bool {
        let Some(inner) = self.inner.as_ref() else {
            return false;
        };
        guarded(&self.panic, || inner.paces()).unwrap_or(false)
    }
    fn fault_detail(&self) -> Option<&str> {
        let inner = self.inner.as_ref()?;
        guarded(&self.panic, || inner.fault_detail()).flatten()
    }
    fn contained_panic(&self) -> Option<&str> {
        self.panic.get().map(String::as_str)
    }
}

/// A contained link: its ends, taken and each contained when it was
/// built (a panic while opening them is a build error).
pub struct ContainedLink {
    local: Option<Box<dyn LocalLink>>,
    remote: Option<Box<dyn RemoteLink>>,
    wall_clock: bool,
}

impl ContainedLink {
    /// Takes `inner`'s ends and contains each.
    pub fn new(inner: Box<dyn Link>) -> Result<Self, String> {
        let panic = OnceCell::new();
        let opened = guarded(&panic, move || (inner.wall_clock(), inner.into_ends()));
        let (wall_clock, ends) = opened.ok_or_else(|| {
            format!(
                "it panicked opening its ends: {}",
                panic.get().map_or("", |s| s.as_str())
            )
        })?;
        Ok(ContainedLink {
            local: ends
                .local
                .map(|l| Box::new(ContainedLocalLink::new(l)) as Box<dyn LocalLink>),
            remote: ends
                .remote
                .map(|r| Box::new(ContainedRemoteLink::new(r)) as Box<dyn RemoteLink>),
            wall_clock,
        })
    }
}

impl Link for ContainedLink {
    fn into_ends(self: Box<Self>) -> OpenEnds {
        OpenEnds {
            local: self.local,
            remote: self.remote,
        }
    }
    fn wall_clock(&self) -> bool {
        self.wall_clock
    }
}

/// A contained local link end; after a panic it sends nothing and
/// delivers nothing, and keeps the last counts.
pub struct ContainedLocalLink {
    inner: Box<dyn LocalLink>,
    stats: (LinkStats, LinkStats),
    panic: OnceCell<String>,
}

impl ContainedLocalLink {
    fn new(inner: Box<dyn LocalLink>) -> Self {
        ContainedLocalLink {
            inner,
            stats: Default::default(),
            panic: OnceCell::new(),
        }
    }
}

impl LocalLink for ContainedLocalLink {
    fn send_command(&mut self, now: f64, msg: &CommandMsg) -> Result<(), Fault> {
        let inner = &mut self.inner;
        let sent = guarded(&self.panic, || inner.send_command(now, msg)).unwrap_or(Err(PANICKED));
        let inner = &self.inner;
        if let Some(stats) = guarded(&self.panic, || inner.stats()) {
            self.stats = stats;
        }
        sent
    }
    fn receive_report(&mut self, now: f64) -> Option<ReportMsg> {
        let inner = &mut self.inner;
        guarded(&self.panic, || inner.receive_report(now)).flatten()
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        let inner = &self.inner;
        guarded(&self.panic, || inner.stats()).unwrap_or(self.stats)
    }
    fn finish(&mut self, now: f64) {
        let inner = &mut self.inner;
        guarded(&self.panic, || inner.finish(now));
    }
    fn peer(&self) -> PeerStatus {
        let inner = &self.inner;
        guarded(&self.panic, || inner.peer()).unwrap_or_default()
    }
    fn notes(&self) -> Vec<String> {
        let inner = &self.inner;
        guarded(&self.panic, || inner.notes()).unwrap_or_default()
    }
    fn contained_panic(&self) -> Option<&str> {
        self.panic.get().map(String::as_str)
    }
}

/// A contained remote link end (see [`ContainedLocalLink`]).
pub struct ContainedRemoteLink {
    inner: Box<dyn RemoteLink>,
    stats: (LinkStats, LinkStats),
    panic: OnceCell<String>,
}

impl ContainedRemoteLink {
    fn new(inner: Box<dyn RemoteLink>) -> Self {
        ContainedRemoteLink {
            inner,
            stats: Default::default(),
            panic: OnceCell::new(),
        }
    }
}

impl RemoteLink for ContainedRemoteLink {
    fn receive_command(&mut self, now: f64) -> Option<CommandMsg> {
        let inner = &mut self.inner;
        guarded(&self.panic, || inner.receive_command(now)).flatten()
    }
    fn send_report(&mut self, now: f64, msg: &ReportMsg) -> Result<(), Fault> {
        let inner = &mut self.inner;
        let sent = guarded(&self.panic, || inner.send_report(now, msg)).unwrap_or(Err(PANICKED));
        let inner = &self.inner;
        if let Some(stats) = guarded(&self.panic, || inner.stats()) {
            self.stats = stats;
        }
        sent
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        let inner = &self.inner;
        guarded(&self.panic, || inner.stats()).unwrap_or(self.stats)
    }
    fn peer(&self) -> PeerStatus {
        let inner = &self.inner;
        guarded(&self.panic, || inner.peer()).unwrap_or_default()
    }
    fn notes(&self) -> Vec<String> {
        let inner = &self.inner;
        guarded(&self.panic, || inner.notes()).unwrap_or_default()
    }
    fn contained_panic(&self) -> Option<&str> {
        self.panic.get().map(String::as_str)
    }
}
