//! Typed plugin configuration: the contract between a plugin's `params` in an
//! environment file and the plugin's own config type.
//!
//! A plugin author writes a struct with `#[derive(Serialize, Deserialize)]`,
//! `#[serde(default, deny_unknown_fields)]` and a `Default` that holds the
//! documented defaults, validates ranges with the helpers in
//! [`super::check`], and lists each field in [`PluginConfig::PARAMS`].

use super::span::{parse_fragment, FragmentError};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Documentation of one configuration parameter, shown by `mmt plugins`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParamDoc {
    /// Field name as written in RON.
    pub name: &'static str,
    /// SI unit, `"-"` for dimensionless.
    pub unit: &'static str,
    /// Allowed values, e.g. `"(0, 1]"`.
    pub range: &'static str,
    /// What the parameter does, with the thesis section where there is one.
    pub doc: &'static str,
}

/// A plugin's typed configuration.
pub trait PluginConfig: Serialize + DeserializeOwned + Default + 'static {
    /// One entry per field, in declaration order.
    const PARAMS: &'static [ParamDoc];
}

/// Parses a plugin's `params` (None: all defaults).
pub fn parse<C: PluginConfig>(raw: Option<&str>) -> Result<C, FragmentError> {
    match raw {
        None => Ok(C::default()),
        Some(text) => parse_fragment(text),
    }
}

/// Parses and re-serializes a plugin's `params` with every default filled in.
pub fn resolve<C: PluginConfig>(raw: Option<&str>) -> Result<String, FragmentError> {
    parse::<C>(raw).map(|c| to_ron(&c))
}

/// The default config as RON.
pub fn defaults<C: PluginConfig>() -> String {
    to_ron(&C::default())
}

/// Compact, single-line RON for a resolved config.
pub fn to_ron<T: Serialize>(value: &T) -> String {
    let pretty = ron::ser::PrettyConfig::new()
        .compact_structs(true)
        .compact_arrays(true)
        .new_line(" ")
        .indentor("");
    ron::ser::to_string_pretty(value, pretty).unwrap_or_else(|e| format!("<unserializable: {e}>"))
}

/// The default value of each parameter, as RON text, for documentation.
pub fn default_values<C: PluginConfig>() -> Vec<(&'static str, String)> {
    let value: Option<ron::Value> =
        ron::from_str(&ron::to_string(&C::default()).unwrap_or_default()).ok();
    C::PARAMS
        .iter()
        .map(|p| {
            let v = match &value {
                Some(ron::Value::Map(map)) => map
                    .get(&ron::Value::String(p.name.to_string()))
                    .map(|v| ron::to_string(v).unwrap_or_default())
                    .unwrap_or_else(|| "-".into()),
                _ => "-".into(),
            };
            (p.name, v)
        })
        .collect()
}
