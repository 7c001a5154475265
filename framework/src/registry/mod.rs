//! The plugin registry: every kind of every family, compiled in or loaded
//! from a shared object, with where it came from.

pub mod containment;
pub use containment::Contained;
mod describe;
mod family;
pub mod library;
mod plugin_error;

pub use describe::{descriptions, KindDescription, ParamDescription};
pub use family::{
    build_contained, for_each_inventory_factory, AnyFactory, Configure, DetectorFamily,
    EstimatorFamily, Factory, Family, HapticFamily, LinkFamily, PolicyFamily, Registered,
    RobotFamily, Source, SubmodelFamily, Table, FAMILY_NAMES,
};
use family::{for_each_family, FamilyVisitor};
pub use library::{
    no_init, register_inventory_catching_panics, LibraryError, PluginDeclaration, PluginRegistrar,
    PLUGIN_ABI_VERSION,
};
pub use plugin_error::PluginError;

/// Every registered kind, by family.
#[derive(Default)]
pub struct Registry {
    submodels: Table<SubmodelFamily>,
    estimators: Table<EstimatorFamily>,
    detectors: Table<DetectorFamily>,
    policies: Table<PolicyFamily>,
    haptics: Table<HapticFamily>,
    robots: Table<RobotFamily>,
    links: Table<LinkFamily>,
    libraries: Vec<std::path::PathBuf>,
}

/// A kind registered twice.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{family} kind `{kind}` is registered twice: by {first} and by {second}")]
pub struct DuplicateKind {
    /// Family name.
    pub family: &'static str,
    /// Kind name.
    pub kind: &'static str,
    /// Where the first registration came from.
    pub first: Source,
    /// Where the second came from.
    pub second: Source,
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// A registry with every plugin compiled into this binary. Link the
    /// `mmt-all` crate (and call its `link()`) so that none is dropped.
    pub fn builtin() -> Result<Self, DuplicateKind> {
        let mut registry = Registry::new();
        let mut result = Ok(());
        for_each_inventory_factory(|any| {
            if result.is_ok() {
                let origin = any.origin();
                result = registry.add(any, Source::Builtin(origin));
            }
        });
        result.map(|()| registry)
    }

    /// The table of family `F`.
    pub fn table<F: Family>(&self) -> &Table<F> {
        F::table(self)
    }

    /// Looks up a kind of family `F`.
    pub fn get<F: Family>(&self, kind: &str) -> Option<&Registered<F>> {
        F::table(self).get(kind)
    }

    /// Builds a plugin of family `F` from resolved params.
    pub fn build<F: Family>(
        &self,
        kind: &str,
        params: &str,
        args: &F::Args,
    ) -> Result<Contained<F::Object>, PluginError> {
        let entry = self
            .get::<F>(kind)
            .ok_or_else(|| PluginError::UnknownKind {
                family: F::NAME,
                kind: kind.to_string(),
            })?;
        let plugin = (entry.factory.build)(params, args)?;
        // A built-in kind unwinds with this binary's std: caught in line.
        Ok(match entry.source {
            Source::Builtin(_) => plugin.native(),
            Source::Library { .. } => plugin,
        })
    }

    /// The translational impedance a `kind` with resolved `params` declares
    /// ([`crate::params::PluginConfig::impedance`]), read from the config
    /// alone: the driver is not built, so a process that runs only the
    /// local site can still copy the remote robot's impedance.
    pub fn impedance<F: Family>(
        &self,
        kind: &str,
        params: &str,
    ) -> Option<crate::rendering::Coupling> {
        (self.get::<F>(kind)?.factory.impedance)(params)
    }

    /// Registers one factory; a kind already present is an error naming both sources.
    pub fn add(&mut self, any: AnyFactory, source: Source) -> Result<(), DuplicateKind> {
        any.add_to(self, source)
    }

    pub(crate) fn insert<F: Family>(
        &mut self,
        factory: &'static Factory<F>,
        source: Source,
    ) -> Result<(), DuplicateKind> {
        let table = F::table_mut(self);
        if let Some(existing) = table.entries.get(factory.kind) {
            return Err(DuplicateKind {
                family: F::NAME,
                kind: factory.kind,
                first: existing.source.clone(),
                second: source,
            });
        }
        table
            .entries
            .insert(factory.kind, Registered { factory, source });
        Ok(())
    }
}
