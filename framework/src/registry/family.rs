//! Plugin families and their factories.
//!
//! A factory is a `'static` table of function pointers and texts: the kind
//! name, where it comes from, its parameter docs, and how to resolve its params
//! and build it. Built-ins submit one with [`crate::register_plugin!`]; a
//! shared object hands its own to the host (see [`super::library`]).

use super::containment::{catch, panic_text, Contained};
use super::{PluginError, Registry};
use crate::params::span::FragmentError;
use crate::params::ParamDoc;
use crate::plugin::{
    Detector, DetectorArgs, Estimator, EstimatorArgs, HapticArgs, HapticDriver, Link, LinkArgs,
    PolicyArgs, RobotArgs, RobotDriver, Submodel, SubmodelArgs, SwitchingPolicy, MAX_CHANNELS,
    MAX_PARAMETERS,
};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// A plugin family: the trait its plugins implement and what they are built with.
pub trait Family: Sized + 'static {
    /// The family's trait object, e.g. `dyn Submodel`.
    type Object: ?Sized;
    /// What a plugin is built with besides its config.
    type Args;
    /// Family name as shown to users, e.g. `"submodel"`.
    const NAME: &'static str;
    /// The registry's table of this family.
    fn table(registry: &Registry) -> &Table<Self>;
    /// The registry's table of this family, mutably.
    fn table_mut(registry: &mut Registry) -> &mut Table<Self>;
    /// Wraps a factory of this family for a shared object's registrar.
    fn any(factory: &'static Factory<Self>) -> AnyFactory;
    /// Checks a freshly built, contained plugin ([`super::containment`]):
    /// an error if it misdescribes itself or panics describing itself.
    fn contain(plugin: Contained<Self::Object>) -> Result<Contained<Self::Object>, PluginError>;
}

/// How to make one kind of plugin.
pub struct Factory<F: Family> {
    /// Kind name, as written in `kind: "..."`.
    pub kind: &'static str,
    /// The crate that registers it (its `CARGO_PKG_NAME`).
    pub origin: &'static str,
    /// One line on what it is, with the thesis section.
    pub summary: &'static str,
    /// Parameter docs.
    pub params: &'static [ParamDoc],
    /// Default value of each parameter as RON.
    pub defaults: fn() -> Vec<(&'static str, String)>,
    /// Parses `params` (None: defaults) into resolved RON, or says what is wrong.
    pub resolve: fn(Option<&str>) -> Result<String, FragmentError>,
    /// Builds the plugin from resolved params.
    pub build: BuildFn<F>,
    /// The translational impedance resolved params declare, for a robot
    /// driver ([`crate::params::PluginConfig::impedance`]).
    pub impedance: fn(&str) -> Option<crate::rendering::Coupling>,
    /// The resolved params' [`crate::params::PluginConfig::preflight`].
    pub preflight: fn(&str) -> Result<(), String>,
    /// [`crate::params::PluginConfig::PLAYS_SCENARIO`]: a scripted
    /// operator, which needs the environment's scenario.
    pub plays_scenario: bool,
}

/// A factory's constructor: resolved params and the family's args to a boxed plugin.
pub type BuildFn<F> =
    fn(&str, &<F as Family>::Args) -> Result<Contained<<F as Family>::Object>, PluginError>;

/// Where a registered kind comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    /// Compiled in, by the named crate.
    Builtin(&'static str),
    /// Loaded from a shared object, by the named crate.
    Library {
        /// The shared object.
        path: std::path::PathBuf,
        /// The crate inside it that registered the kind.
        origin: &'static str,
    },
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::Builtin(origin) => write!(f, "built-in crate `{origin}`"),
            Source::Library { path, origin } => {
                write!(f, "crate `{origin}` in shared object {}", path.display())
            }
        }
    }
}

/// A registered kind.
pub struct Registered<F: Family> {
    /// Its factory.
    pub factory: &'static Factory<F>,
    /// Where it comes from.
    pub source: Source,
}

/// The registered kinds of one family, sorted by name.
pub struct Table<F: Family> {
    pub(crate) entries: std::collections::BTreeMap<&'static str, Registered<F>>,
}

impl<F: Family> Default for Table<F> {
    fn default() -> Self {
        Table {
            entries: Default::default(),
        }
    }
}

impl<F: Family> Table<F> {
    /// Looks a kind up.
    pub fn get(&self, kind: &str) -> Option<&Registered<F>> {
        self.entries.get(kind)
    }

    /// Every kind, sorted by name.
    pub fn iter(&self) -> impl Iterator<Item = &Registered<F>> {
        self.entries.values()
    }

    /// Every kind name, sorted.
    pub fn kinds(&self) -> Vec<&'static str> {
        self.entries.keys().copied().collect()
    }
}

macro_rules! families {
    ($($(#[$doc:meta])* $fam:ident, $obj:ty, $args:ty, $name:literal, $field:ident, $variant:ident, $contain:expr;)*) => {
        $(
            $(#[$doc])*
            pub struct $fam;
            impl Family for $fam {
                type Object = $obj;
                type Args = $args;
                const NAME: &'static str = $name;
                fn table(registry: &Registry) -> &Table<Self> { &registry.$field }
                fn table_mut(registry: &mut Registry) -> &mut Table<Self> { &mut registry.$field }
                fn any(factory: &'static Factory<Self>) -> AnyFactory { AnyFactory::$variant(factory) }
                fn contain(plugin: Contained<$obj>) -> Result<Contained<$obj>, PluginError> {
                    let contain: fn(Contained<$obj>) -> Result<Contained<$obj>, PluginError> = $contain;
                    contain(plugin)
                }
            }
            inventory::collect!(Factory<$fam>);
        )*

        /// A factory of any family, as a shared object hands it to the host.
        #[derive(Clone, Copy)]
        pub enum AnyFactory {
            $($(#[$doc])* $variant(&'static Factory<$fam>),)*
        }

        impl AnyFactory {
            /// The crate that registered it (its `CARGO_PKG_NAME`).
            pub fn origin(&self) -> &'static str {
                match self { $(AnyFactory::$variant(f) => f.origin,)* }
            }

            /// Adds it to its family's table in `registry`.
            pub(crate) fn add_to(self, registry: &mut Registry, source: Source) -> Result<(), super::DuplicateKind> {
                match self { $(AnyFactory::$variant(f) => registry.insert(f, source),)* }
            }
        }

        /// Every family's name, in the order `mmt plugins` lists them.
        pub const FAMILY_NAMES: &[&str] = &[$($name,)*];

        /// Calls `visit` with each family, in the order `mmt plugins` lists them.
        pub(crate) fn for_each_family(visit: &mut impl FamilyVisitor) {
            $(visit.visit::<$fam>();)*
        }

        /// Hands every factory this binary's inventory holds to `sink`, in a
        /// stable order (family, then kind).
        pub fn for_each_inventory_factory(mut sink: impl FnMut(AnyFactory)) {
            $(
                let mut v: Vec<&'static Factory<$fam>> = inventory::iter::<Factory<$fam>>.into_iter().collect();
                v.sort_by_key(|f| f.kind);
                for f in v { sink(AnyFactory::$variant(f)); }
            )*
        }
    };
}

families! {
    /// Submodels (§4).
    SubmodelFamily, dyn Submodel, SubmodelArgs, "submodel", submodels, Submodel,
        check_submodel;
    /// Estimators (§5.2.3).
    EstimatorFamily, dyn Estimator, EstimatorArgs, "estimator", estimators, Estimator,
        Ok;
    /// Transition detectors (§4.6, §5.3.3-§5.3.4).
    DetectorFamily, dyn Detector, DetectorArgs, "detector", detectors, Detector,
        |d| describes(d, "naming its site", |d| d.site());
    /// Switching policies (§5.2.4, §5.3.5).
    PolicyFamily, dyn SwitchingPolicy, PolicyArgs, "policy", policies, Policy,
        Ok;
    /// Haptic master drivers.
    HapticFamily, dyn HapticDriver, HapticArgs, "haptic driver", haptics, Haptic,
        |h| describes(h.releasing(), "stating its limits", |h| h.limits());
    /// Robot drivers.
    RobotFamily, dyn RobotDriver, RobotArgs, "robot driver", robots, Robot,
        |r| Ok(r.releasing());
    /// Links between the sites.
    LinkFamily, dyn Link, LinkArgs, "link", links, Link,
        Ok;
}

/// What visits every family in turn ([`for_each_family`]).
pub(crate) trait FamilyVisitor {
    /// Called once with family `F`.
    fn visit<F: Family>(&mut self);
}

/// `plugin`, unless it panics answering `what` (a build error).
fn describes<T: ?Sized, R>(
    plugin: Contained<T>,
    doing: &'static str,
    answer: impl FnOnce(&T) -> R,
) -> Result<Contained<T>, PluginError> {
    if plugin.read(None, |p| Some(answer(p))).is_none() {
        return Err(PluginError::Panicked {
            doing,
            message: plugin.panic().unwrap_or("").to_string(),
        });
    }
    Ok(plugin)
}

/// A submodel's declared parameters, θ₀ and channels must fit the
/// runtime's fixed-size buffers and hold values.
fn check_submodel(model: Contained<dyn Submodel>) -> Result<Contained<dyn Submodel>, PluginError> {
    let model = describes(model, "describing itself", |m| {
        (m.parameters().len(), m.initial_parameters().len())
    })?;
    let (parameters, initial, channels) = model.read((0, 0, 0), |m| {
        (
            m.parameters().len(),
            m.initial_parameters().len(),
            m.channels().len(),
        )
    });
    if parameters > MAX_PARAMETERS || initial != parameters {
        return Err(PluginError::Misdeclared(format!(
            "it declares {parameters} parameters and {initial} initial values (at most {MAX_PARAMETERS}, and as many values as parameters)"
        )));
    }
    let empty = model.read(None, |m| {
        m.parameters()
            .iter()
            .find(|p| p.min.is_nan() || p.max.is_nan() || p.min > p.max)
            .map(|p| (p.name, p.min, p.max))
    });
    if let Some((name, min, max)) = empty {
        return Err(PluginError::Misdeclared(format!(
            "its parameter `{name}` declares the range [{min}, {max}], which holds no value"
        )));
    }
    if channels > MAX_CHANNELS {
        return Err(PluginError::Misdeclared(format!(
            "it declares {channels} channels, at most {MAX_CHANNELS} are allowed"
        )));
    }
    Ok(model)
}

/// Registers a compiled-in plugin.
///
/// `$ty` implements the family's trait and [`Configure`]; the macro submits a
/// [`Factory`] to the family's inventory:
///
/// ```text
/// mmt_framework::register_plugin!(SubmodelFamily, "inertial", Inertial,
///     "free-space inertia F = m (a - g), §4.4");
/// ```
#[macro_export]
macro_rules! register_plugin {
    ($family:ident, $kind:literal, $ty:ty, $summary:literal) => {
        $crate::__private::inventory::submit! {{
            type MmtPluginConfig = <$ty as $crate::registry::Configure<$crate::registry::$family>>::Config;
            $crate::registry::Factory::<$crate::registry::$family> {
                kind: $kind,
                origin: env!("CARGO_PKG_NAME"),
                summary: $summary,
                params: <MmtPluginConfig as $crate::params::PluginConfig>::PARAMS,
                defaults: $crate::params::default_values::<MmtPluginConfig>,
                resolve: $crate::params::resolve::<MmtPluginConfig>,
                impedance: $crate::params::impedance::<MmtPluginConfig>,
                preflight: $crate::params::preflight::<MmtPluginConfig>,
                plays_scenario: <MmtPluginConfig as $crate::params::PluginConfig>::PLAYS_SCENARIO,
                // Built and contained by code instantiated here, in the
                // plugin's crate: for a shared object its panics are caught by
                // its own std (see `registry::containment`).
                build: |raw, args| $crate::registry::build_contained::<$crate::registry::$family>(|| {
                    let config = $crate::params::parse::<MmtPluginConfig>(Some(raw))
                        .map_err(|e| $crate::registry::PluginError::Params(e.message))?;
                    let plugin = <$ty as $crate::registry::Configure<$crate::registry::$family>>::configure(config, args)
                        .map_err($crate::registry::PluginError::Refused)?;
                    Ok(Box::new(plugin) as Box<<$crate::registry::$family as $crate::registry::Family>::Object>)
                }),
            }
        }}
    };
}

/// Configure-time construction of a plugin of family `F` from its typed config.
pub trait Configure<F: Family>: Sized {
    /// The plugin's typed config.
    type Config: crate::params::PluginConfig;
    /// Builds the plugin; every allocation it needs happens here.
    fn configure(config: Self::Config, args: &F::Args) -> Result<Self, String>;
}

/// Builds a plugin under `catch_unwind` (a panicking constructor becomes an
/// error) and contains the result with this crate's [`catch`]. Called by
/// every factory's `build`, so both are instantiated in the plugin's crate.
pub fn build_contained<F: Family>(
    build: impl FnOnce() -> Result<Box<F::Object>, PluginError>,
) -> Result<Contained<F::Object>, PluginError> {
    match catch_unwind(AssertUnwindSafe(build)) {
        Ok(Ok(plugin)) => F::contain(Contained::new(plugin, catch)),
        Ok(Err(e)) => Err(e),
        Err(payload) => Err(PluginError::Panicked {
            doing: "while being built",
            message: panic_text(payload.as_ref()),
        }),
    }
}
