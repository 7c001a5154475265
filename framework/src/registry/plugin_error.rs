//! Why the registry could not build a plugin: a typed error, so that the
//! host tells a plugin that refused its config from one that panicked or
//! misdescribed itself, without reading its text. Each message reads as
//! the sentence that follows "family `id` (kind `k`, source): ".

/// Why a plugin could not be built ([`super::Registry::build`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PluginError {
    /// No kind of that name is registered in the family.
    #[error("no {family} kind `{kind}` is registered")]
    UnknownKind {
        /// The family's name, e.g. "submodel".
        family: &'static str,
        /// The kind asked for.
        kind: String,
    },
    /// The resolved params did not parse into the plugin's config.
    #[error("{0}")]
    Params(String),
    /// The plugin's `configure` refused its config (the plugin's own words).
    #[error("{0}")]
    Refused(String),
    /// The plugin panicked while being built, or while describing itself
    /// (`doing`: "while being built", "describing itself", ...).
    #[error("it panicked {doing}: {message}")]
    Panicked {
        /// What it was asked when it panicked.
        doing: &'static str,
        /// The panic's message.
        message: String,
    },
    /// What the plugin declares does not fit the runtime (a submodel's
    /// parameters beyond the fixed-size buffers, an empty range).
    #[error("{0}")]
    Misdeclared(String),
}
