//! The human-readable listing of every registered kind (`mmt plugins`).

use super::{
    DetectorFamily, EstimatorFamily, Family, HapticFamily, LinkFamily, PolicyFamily, Registry,
    RobotFamily, Source, SubmodelFamily,
};
use std::fmt::Write;

fn family<F: Family>(registry: &Registry, out: &mut String) {
    let table = registry.table::<F>();
    let _ = writeln!(out, "{} kinds:", F::NAME);
    if table.iter().next().is_none() {
        let _ = writeln!(out, "  (none registered)");
    }
    for entry in table.iter() {
        let f = entry.factory;
        let source = match &entry.source {
            Source::Builtin(origin) => format!("built-in, {origin}"),
            Source::Library { path, origin } => format!(
                "{origin}, loaded from {}",
                path.file_name().map_or_else(
                    || path.display().to_string(),
                    |n| n.to_string_lossy().into_owned()
                )
            ),
        };
        let _ = writeln!(out, "  {} ({source})", f.kind);
        let _ = writeln!(out, "    {}", f.summary);
        let defaults = (f.defaults)();
        for p in f.params {
            let default = defaults
                .iter()
                .find(|(n, _)| *n == p.name)
                .map_or("-", |(_, v)| v.as_str());
            let _ = writeln!(
                out,
                "    {:<22} = {:<10} [{}] in {}: {}",
                p.name, default, p.unit, p.range, p.doc
            );
        }
    }
    out.push('\n');
}

/// Every family's kinds with their parameters, units, ranges and defaults.
pub fn describe(registry: &Registry) -> String {
    let mut out = String::new();
    family::<SubmodelFamily>(registry, &mut out);
    family::<EstimatorFamily>(registry, &mut out);
    family::<DetectorFamily>(registry, &mut out);
    family::<PolicyFamily>(registry, &mut out);
    family::<HapticFamily>(registry, &mut out);
    family::<RobotFamily>(registry, &mut out);
    family::<LinkFamily>(registry, &mut out);
    out.truncate(out.trim_end().len());
    out.push('\n');
    out
}
