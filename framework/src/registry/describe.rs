//! Every registered kind with its parameters (`mmt plugins`): as a
//! human-readable listing, and as data for tools (`mmt plugins --json`).

use super::{
    DetectorFamily, EstimatorFamily, Family, HapticFamily, LinkFamily, PolicyFamily, Registry,
    RobotFamily, Source, SubmodelFamily,
};
use serde::Serialize;
use std::fmt::Write;
use std::path::PathBuf;

/// One registered kind: what `mmt plugins` lists for it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KindDescription {
    /// Its family (`"submodel"`, `"estimator"`, …), as environment files name it.
    pub family: &'static str,
    /// The kind, as an entry's `kind:` names it.
    pub kind: &'static str,
    /// One line on what it is.
    pub summary: &'static str,
    /// The crate that registered it.
    pub origin: &'static str,
    /// The shared object it was loaded from; None when compiled in.
    pub library: Option<PathBuf>,
    /// Its `params: (...)`, in declaration order.
    pub params: Vec<ParamDescription>,
}

/// One parameter of a kind.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParamDescription {
    /// The field's name in RON.
    pub name: &'static str,
    /// SI unit, `"-"` for none.
    pub unit: &'static str,
    /// Allowed values.
    pub range: &'static str,
    /// What it does.
    pub doc: &'static str,
    /// Its default, as RON text (None where the config's default has no
    /// such field).
    pub default: Option<String>,
}

fn family<F: Family>(registry: &Registry, out: &mut Vec<KindDescription>) {
    for entry in registry.table::<F>().iter() {
        let f = entry.factory;
        let (origin, library) = match &entry.source {
            Source::Builtin(origin) => (*origin, None),
            Source::Library { path, origin } => (*origin, Some(path.clone())),
        };
        let defaults = (f.defaults)();
        out.push(KindDescription {
            family: F::NAME,
            kind: f.kind,
            summary: f.summary,
            origin,
            library,
            params: f
                .params
                .iter()
                .map(|p| ParamDescription {
                    name: p.name,
                    unit: p.unit,
                    range: p.range,
                    doc: p.doc,
                    default: defaults
                        .iter()
                        .find(|(n, _)| *n == p.name)
                        .map(|(_, v)| v.clone()),
                })
                .collect(),
        });
    }
}

/// The family names in the order they are listed.
const FAMILIES: [&str; 7] = [
    SubmodelFamily::NAME,
    EstimatorFamily::NAME,
    DetectorFamily::NAME,
    PolicyFamily::NAME,
    HapticFamily::NAME,
    RobotFamily::NAME,
    LinkFamily::NAME,
];

/// Every registered kind, family by family.
pub fn descriptions(registry: &Registry) -> Vec<KindDescription> {
    let mut out = Vec::new();
    family::<SubmodelFamily>(registry, &mut out);
    family::<EstimatorFamily>(registry, &mut out);
    family::<DetectorFamily>(registry, &mut out);
    family::<PolicyFamily>(registry, &mut out);
    family::<HapticFamily>(registry, &mut out);
    family::<RobotFamily>(registry, &mut out);
    family::<LinkFamily>(registry, &mut out);
    out
}

/// Every family's kinds with their parameters, units, ranges and defaults.
pub fn describe(registry: &Registry) -> String {
    let kinds = descriptions(registry);
    let mut out = String::new();
    for name in FAMILIES {
        let _ = writeln!(out, "{name} kinds:");
        let mut any = false;
        for k in kinds.iter().filter(|k| k.family == name) {
            any = true;
            let source = match &k.library {
                None => format!("built-in, {}", k.origin),
                Some(path) => format!(
                    "{}, loaded from {}",
                    k.origin,
                    path.file_name().map_or_else(
                        || path.display().to_string(),
                        |n| n.to_string_lossy().into_owned()
                    )
                ),
            };
            let _ = writeln!(out, "  {} ({source})", k.kind);
            let _ = writeln!(out, "    {}", k.summary);
            for p in &k.params {
                let _ = writeln!(
                    out,
                    "    {:<22} = {:<10} [{}] in {}: {}",
                    p.name,
                    p.default.as_deref().unwrap_or("-"),
                    p.unit,
                    p.range,
                    p.doc
                );
            }
        }
        if !any {
            let _ = writeln!(out, "  (none registered)");
        }
        out.push('\n');
    }
    out.truncate(out.trim_end().len());
    out.push('\n');
    out
}
