//! Every registered kind with its parameters (`mmt plugins`): as a
//! human-readable listing, and as data for tools (`mmt plugins --json`).

use super::{for_each_family, Family, FamilyVisitor, Registry, Source};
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

/// Collects each family's kinds, and the families' names in order.
struct Collect<'a> {
    registry: &'a Registry,
    kinds: Vec<KindDescription>,
    families: Vec<&'static str>,
}

impl FamilyVisitor for Collect<'_> {
    fn visit<F: Family>(&mut self) {
        self.families.push(F::NAME);
        for entry in self.registry.table::<F>().iter() {
            let f = entry.factory;
            let (origin, library) = match &entry.source {
                Source::Builtin(origin) => (*origin, None),
                Source::Library { path, origin } => (*origin, Some(path.clone())),
            };
            let defaults = (f.defaults)();
            let default = |name| {
                defaults
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map(|d| d.1.clone())
            };
            self.kinds.push(KindDescription {
                family: F::NAME,
                kind: f.kind,
                summary: f.summary,
                origin,
                library,
                params: (f.params.iter())
                    .map(|p| ParamDescription {
                        name: p.name,
                        unit: p.unit,
                        range: p.range,
                        doc: p.doc,
                        default: default(p.name),
                    })
                    .collect(),
            });
        }
    }
}

fn collect(registry: &Registry) -> Collect<'_> {
    let mut c = Collect {
        registry,
        kinds: Vec::new(),
        families: Vec::new(),
    };
    for_each_family(&mut c);
    c
}

/// Every registered kind, family by family.
pub fn descriptions(registry: &Registry) -> Vec<KindDescription> {
    collect(registry).kinds
}

/// Every family's kinds with their parameters, units, ranges and defaults.
pub fn describe(registry: &Registry) -> String {
    let Collect {
        kinds, families, ..
    } = collect(registry);
    let mut out = String::new();
    for name in families {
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
