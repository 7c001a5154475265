//! Typed plugin configuration: the contract between a plugin's `params` in an
//! environment file and the plugin's own config type.
//!
//! A plugin author writes a struct with `#[derive(Serialize, Deserialize)]`,
//! `#[serde(default, deny_unknown_fields)]` and a `Default` that holds the
//! documented defaults, validates ranges with the helpers in
//! [`super::check`], and lists each field in [`PluginConfig::PARAMS`].

pub mod span;

/// `#[derive(PluginConfig)]`: the parameter documentation from the fields (see `mmt_derive`).
pub use mmt_derive::PluginConfig;

use serde::de::DeserializeOwned;
use serde::Serialize;
use span::{parse_fragment, FragmentError};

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
    /// True for a haptic driver that plays the environment's scenario (a
    /// scripted operator): without a scenario section its run would have
    /// nothing to do, and `mmt check` refuses it. Set with
    /// `#[plugin_config(plays_scenario)]`.
    const PLAYS_SCENARIO: bool = false;
    /// For a robot driver under Cartesian impedance control: the
    /// translational impedance this config sets, which the local proxy
    /// copies (`rendering: (model: Proxy(coupling: FromRobot))`, design §10).
    /// Every other plugin keeps the default, `None`.
    fn impedance(&self) -> Option<crate::rendering::Coupling> {
        None
    }
    /// What `mmt check` verifies beyond each value's own range, before a
    /// run would find it: a file the config names exists and reads (a link
    /// key), fields that must agree. Must not touch the network or a
    /// device. The default finds nothing wrong.
    fn preflight(&self) -> Result<(), String> {
        Ok(())
    }
}

/// [`PluginConfig::preflight`] of a plugin's resolved `params`.
pub fn preflight<C: PluginConfig>(resolved: &str) -> Result<(), String> {
    parse::<C>(Some(resolved))
        .map_err(|e| e.message)?
        .preflight()
}

/// The impedance a plugin's resolved `params` declare
/// ([`PluginConfig::impedance`]); `None` also when they do not parse.
pub fn impedance<C: PluginConfig>(raw: &str) -> Option<crate::rendering::Coupling> {
    parse::<C>(Some(raw)).ok()?.impedance()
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
    let text = ron::to_string(&C::default()).unwrap_or_default();
    let fields = top_level_fields(&text);
    C::PARAMS
        .iter()
        .map(|p| {
            let v = fields
                .iter()
                .find(|(name, _)| name == p.name)
                .map_or_else(|| "-".to_string(), |(_, v)| v.clone());
            (p.name, v)
        })
        .collect()
}

/// Splits compact RON `(a:1,b:(2,3))` into its top-level `(name, value)` pairs.
fn top_level_fields(text: &str) -> Vec<(String, String)> {
    let inner = text
        .trim()
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .unwrap_or("");
    let (mut depth, mut in_string, mut escaped) = (0i32, false, false);
    let mut parts = Vec::new();
    let mut start = 0;
    for (i, c) in inner.char_indices() {
        if in_string {
            match c {
                _ if escaped => escaped = false,
                '\\' => escaped = true,
                '"' => in_string = false,
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_string = true,
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts
        .into_iter()
        .filter_map(|p| {
            let (name, value) = p.split_once(':')?;
            Some((name.trim().to_string(), value.trim().to_string()))
        })
        .collect()
}

/// The RON options every environment file is read with: `Some` may be left
/// out (`policy: (kind: "x")` instead of `policy: Some((kind: "x"))`).
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

#[cfg(test)]
mod tests {
    use super::top_level_fields;

    #[test]
    fn fields_split_at_the_top_level_only() {
        let f = top_level_fields(r#"(a:1.0,b:(2,3),c:"x,(y",d:[1,2])"#);
        let want = [
            ("a", "1.0"),
            ("b", "(2,3)"),
            ("c", "\"x,(y\""),
            ("d", "[1,2]"),
        ];
        assert_eq!(f.len(), 4);
        for ((n, v), (wn, wv)) in f.iter().zip(want) {
            assert_eq!((n.as_str(), v.as_str()), (wn, wv));
        }
    }
}
