//! Overrides that merge: a file's section is laid over the same section of
//! the files it includes, field by field.
//!
//! The rule, as a user of layered configuration expects it:
//!
//! - a struct (`world`, `world.grasped`, `run`, `system`, `rig`, …) merges:
//!   the fields a later file writes replace the earlier ones, the others
//!   are kept;
//! - a list (`world.objects`, `system.submodels`, `system.detectors`,
//!   `scenario.steps`) is replaced whole;
//! - a plugin entry (`system.estimator`, `system.policy`, `rig.haptic`, …)
//!   of the same `kind` merges its `params` field by field; of another kind
//!   it is replaced whole (another plugin's parameters mean nothing to it);
//! - `system.rendering` is replaced whole (its model's fields mean nothing
//!   to another model), and so is `system.map`.
//!
//! Which fields a file wrote is read from its text parsed as a
//! [`ron::Value`], so that a default filled in by serde is never mistaken
//! for a value written. [`Origins`] keeps, for every value written, the
//! file it came from (`mmt check --explain`).

use crate::params::span::{FileId, RawParams, Spanned};
use ron::Value;
use std::collections::BTreeMap;

/// The keys one file wrote at one level of a section.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Written<'a>(Option<&'a Value>);

impl<'a> Written<'a> {
    /// What a file wrote, from its text parsed as a value.
    pub fn new(value: Option<&'a Value>) -> Self {
        Written(value)
    }

    /// What was written under `key` (an explicit `Some(…)` looked through).
    pub fn get(self, key: &str) -> Written<'a> {
        let inner = match self.0 {
            Some(Value::Map(m)) => m.get(&Value::String(key.to_string())),
            _ => None,
        };
        Written(match inner {
            Some(Value::Option(Some(v))) => Some(v),
            other => other,
        })
    }

    /// True when `key` was written.
    pub fn has(self, key: &str) -> bool {
        matches!(self.0, Some(Value::Map(m)) if m.get(&Value::String(key.to_string())).is_some())
    }
}

/// The file each value written came from, by field path
/// (`world.grasped.mass`); a list is one value.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Origins(BTreeMap<String, FileId>);

impl Origins {
    /// Forgets what was recorded under `path`: it was replaced whole.
    pub(crate) fn clear(&mut self, path: &str) {
        let nested = |k: &String| {
            k == path
                || k.strip_prefix(path)
                    .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
        };
        self.0.retain(|k, _| !nested(k));
    }

    /// Records every value `file` wrote under `path`.
    pub(crate) fn record(&mut self, path: &str, written: Written<'_>, file: FileId) {
        match written.0 {
            Some(Value::Map(m)) if !m.is_empty() => {
                for (k, v) in m.iter() {
                    if let Value::String(k) = k {
                        let v = match v {
                            Value::Option(Some(v)) => v,
                            v => v,
                        };
                        self.record(&join(path, k), Written(Some(v)), file);
                    }
                }
            }
            Some(_) => {
                self.clear(path);
                self.0.insert(path.to_string(), file);
            }
            None => {}
        }
    }

    /// Every value's path and the file it came from, in path order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, FileId)> {
        self.0.iter().map(|(k, f)| (k.as_str(), *f))
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// A section of a file that can be laid over the same section of an
/// earlier one.
pub(crate) trait Overlay: Sized {
    /// Lays `later` over `self`; `written` is what `later`'s file wrote, at
    /// `path`; what is replaced whole is cleared from `origins`.
    fn overlay(&mut self, later: Self, written: Written<'_>, origins: &mut Origins, path: &str);
}

/// An optional section: the first one written is taken whole.
pub(crate) fn overlay_option<T: Overlay>(
    earlier: &mut Option<T>,
    later: Option<T>,
    written: Written<'_>,
    origins: &mut Origins,
    path: &str,
) {
    match (earlier.as_mut(), later) {
        (Some(e), Some(l)) => e.overlay(l, written, origins, path),
        (None, Some(l)) => *earlier = Some(l),
        (_, None) => {}
    }
}

/// Replaces `earlier` with `later` when `key` was written.
pub(crate) fn take<T>(earlier: &mut T, later: T, written: Written<'_>, key: &str) {
    if written.has(key) {
        *earlier = later;
    }
}

/// A plugin entry's `kind` and `params`, and the `params` of the same kind
/// it was laid over, earliest first.
pub(crate) trait Entry {
    fn kind(&self) -> &Spanned<String>;
    fn params_mut(&mut self) -> (&mut Option<RawParams>, &mut Vec<RawParams>);
}

/// Lays one plugin entry over another: of the same kind, the later
/// `params` merge over the earlier; of another kind, replaced whole.
pub(crate) fn overlay_entry<E: Entry>(
    earlier: &mut E,
    mut later: E,
    written: Written<'_>,
    origins: &mut Origins,
    path: &str,
) {
    if earlier.kind().value != later.kind().value {
        origins.clear(path);
        *earlier = later;
        return;
    }
    let (params, layers) = earlier.params_mut();
    let (later_params, _) = later.params_mut();
    if written.has("params") {
        if let Some(p) = params.take() {
            layers.push(p);
        }
        *params = later_params.take();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(text: &str) -> Value {
        crate::params::ron_options().from_str(text).unwrap()
    }

    #[test]
    fn written_keys_are_told_from_defaults_and_origins_follow_the_last_writer() {
        let first = value("(world: (objects: [(id: \"t\")], grasped: (mass: 0.35, size: 0.08)))");
        let later = value("(world: (grasped: Some((mass: 0.5))))");
        let w = Written::new(Some(&later)).get("world");
        assert!(w.has("grasped") && !w.has("objects"));
        assert!(w.get("grasped").has("mass") && !w.get("grasped").has("size"));
        let mut o = Origins::default();
        o.record("", Written::new(Some(&first)), 0);
        o.record("", Written::new(Some(&later)), 1);
        let got: Vec<_> = o.iter().collect();
        assert_eq!(
            got,
            [
                ("world.grasped.mass", 1),
                ("world.grasped.size", 0),
                ("world.objects", 0)
            ]
        );
        o.clear("world.grasped");
        assert_eq!(o.iter().count(), 1);
    }
}
