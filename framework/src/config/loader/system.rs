//! The `system` section's plugins: the submodels (ids unique and valid),
//! the estimator, the detectors and the policy, each resolved against the
//! registry.

use super::Loader;
use crate::config::diagnostic::ConfigError;
use crate::config::environment::{PluginEntry, SubmodelEntry, SystemDoc};
use crate::params::span::{Location, Spanned};
use crate::registry::{DetectorFamily, EstimatorFamily, PolicyFamily, Registry, SubmodelFamily};

/// The estimator, the detectors and the policy, resolved.
type Estimation = (PluginEntry, Vec<PluginEntry>, Option<PluginEntry>);

impl Loader {
    /// The submodels, in order; `system_at` is where the section is written.
    pub(super) fn resolve_submodels(
        &self,
        system: &SystemDoc,
        registry: &mut Registry,
        system_at: &Option<Location>,
    ) -> Result<Vec<SubmodelEntry>, ConfigError> {
        let mut submodels: Vec<SubmodelEntry> = Vec::new();
        let mut seen: Vec<&Spanned<String>> = Vec::new();
        let no_submodels = Vec::new();
        let declared = system.submodels.as_ref().unwrap_or(&no_submodels);
        for (i, s) in declared.iter().enumerate() {
            let field = format!("system.submodels[{i}]");
            if let Some(first) = seen.iter().find(|f| f.value == s.id.value) {
                let (l, c) = first.location.as_ref().map_or((0, 0), |l| {
                    crate::params::span::line_col(&self.files[l.file].text, l.range.start)
                });
                return Err(self
                    .error_at(
                        &s.id.location,
                        format!("duplicate submodel id `{}`", s.id.value),
                    )
                    .field(format!("{field}.id"))
                    .label("second use of this id")
                    .help(format!(
                        "the id is first used at line {l}, column {c}; submodel ids must be unique"
                    )));
            }
            self.check_id(&s.id, &format!("{field}.id"))?;
            seen.push(&s.id);
            let (kind, params) =
                self.resolve_entry::<SubmodelFamily>(registry, &s.kind, &s.params, &[], &field)?;
            submodels.push(SubmodelEntry {
                id: s.id.value.clone(),
                kind,
                params,
            });
        }
        if submodels.is_empty() {
            return Err(self
                .error_at(system_at, "the system has no submodels")
                .field("system.submodels")
                .help("declare at least one submodel, e.g. `(id: \"free\", kind: \"inertial\")`"));
        }
        Ok(submodels)
    }

    /// The estimator, the detectors and the policy.
    pub(super) fn resolve_estimation(
        &self,
        system: &SystemDoc,
        registry: &mut Registry,
        system_at: &Option<Location>,
    ) -> Result<Estimation, ConfigError> {
        let estimator = system.estimator.as_ref().ok_or_else(|| {
            self.error_at(system_at, "the system has no estimator")
                .field("system.estimator")
                .help("add `estimator: (kind: \"rls\")` to the system section")
        })?;
        let estimator = self.entry::<EstimatorFamily>(registry, estimator, "system.estimator")?;
        let mut detectors = Vec::new();
        for (i, d) in system.detectors.iter().enumerate() {
            detectors.push(self.entry::<DetectorFamily>(
                registry,
                d,
                &format!("system.detectors[{i}]"),
            )?);
        }
        let policy = match &system.policy {
            Some(p) => Some(self.entry::<PolicyFamily>(registry, p, "system.policy")?),
            None => None,
        };
        Ok((estimator, detectors, policy))
    }
}
