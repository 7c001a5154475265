//! Every registered kind with its parameters, as data: what `mmt plugins`
//! lists, as text or as JSON for tools.

use super::{for_each_family, Family, FamilyVisitor, Registry, Source};
use serde::Serialize;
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

/// Collects each family's kinds.
struct Collect<'a> {
    registry: &'a Registry,
    kinds: Vec<KindDescription>,
}

impl FamilyVisitor for Collect<'_> {
    fn visit<F: Family>(&mut self) {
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

/// Every registered kind, family by family in [`super::FAMILY_NAMES`]'s order.
pub fn descriptions(registry: &Registry) -> Vec<KindDescription> {
    let mut c = Collect {
        registry,
        kinds: Vec::new(),
    };
    for_each_family(&mut c);
    c.kinds
}
