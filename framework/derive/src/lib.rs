//! `#[derive(PluginConfig)]`: a plugin config's parameter documentation
//! (`PluginConfig::PARAMS`, what `mmt plugins` shows) written once, on the
//! struct's fields.
//!
//! ```text
//! #[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
//! #[serde(default, deny_unknown_fields)]
//! pub struct SpringConfig {
//!     /// Stiffness rendered before any estimate.
//!     #[param(unit = "N/m")]
//!     #[serde(deserialize_with = "check::non_negative")]
//!     pub initial_stiffness: f64,
//! }
//! ```
//!
//! Per field, in declaration order (fields with `#[serde(skip)]` are left out):
//! - `name`: the field's name as RON writes it (a `#[serde(rename = "...")]`
//!   is followed);
//! - `doc`: the first paragraph of the field's doc comment, joined into one
//!   line, without a final period;
//! - `unit`: `#[param(unit = "...")]`, required (`"-"` for none);
//! - `range`: `#[param(range = "...")]`, or read from the field's
//!   `deserialize_with` range check (`check::positive` is `(0, inf)`, and so
//!   on); a field with neither is refused at compile time.
//!
//! The generated code names `::mmt_framework`: the crate depends on
//! mmt-framework under that name.
//!
//! `#[plugin_config(preflight = method, impedance = method)]` on the struct
//! forwards those `PluginConfig` methods to inherent methods of the same
//! signature; `#[plugin_config(plays_scenario)]` sets
//! `PluginConfig::PLAYS_SCENARIO` (a scripted operator's config).

use proc_macro::TokenStream;
use quote::quote;
use syn::{parse_macro_input, Data, DeriveInput, Error, Fields, LitStr};

/// See the crate docs.
#[proc_macro_derive(PluginConfig, attributes(param, plugin_config))]
pub fn derive_plugin_config(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    match expand(&input) {
        Ok(tokens) => tokens.into(),
        Err(e) => e.to_compile_error().into(),
    }
}

/// The range a known `mmt_framework::check` function enforces,
/// as that function's own error message writes it.
fn range_of_check(function: &str) -> Option<&'static str> {
    Some(match function {
        "positive" => "(0, inf)",
        "non_negative" => "[0, inf)",
        "forgetting_factor" => "(0, 1]",
        "fraction_open" => "(0, 1)",
        "probability" => "[0, 1)",
        "at_least_one" => "[1, 1e6]",
        _ => return None,
    })
}

struct FieldDoc {
    name: String,
    unit: String,
    range: String,
    doc: String,
}

fn expand(input: &DeriveInput) -> syn::Result<proc_macro2::TokenStream> {
    let Data::Struct(data) = &input.data else {
        return Err(Error::new_spanned(
            input,
            "#[derive(PluginConfig)] documents the fields of a struct",
        ));
    };
    let Fields::Named(fields) = &data.fields else {
        return Err(Error::new_spanned(
            input,
            "#[derive(PluginConfig)] needs a struct with named fields",
        ));
    };
    let mut docs = Vec::new();
    for field in &fields.named {
        if let Some(doc) = field_doc(field)? {
            docs.push(doc);
        }
    }
    let (mut preflight, mut impedance, mut plays_scenario) = (None, None, false);
    for attr in input
        .attrs
        .iter()
        .filter(|a| a.path().is_ident("plugin_config"))
    {
        attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("plays_scenario") {
                plays_scenario = true;
                return Ok(());
            }
            let method: syn::Ident = meta.value()?.parse()?;
            if meta.path.is_ident("preflight") {
                preflight = Some(method);
            } else if meta.path.is_ident("impedance") {
                impedance = Some(method);
            } else {
                return Err(meta.error("expected `preflight`, `impedance` or `plays_scenario`"));
            }
            Ok(())
        })?;
    }
    let entries = docs.iter().map(|d| {
        let (name, unit, range, doc) = (&d.name, &d.unit, &d.range, &d.doc);
        quote! {
            ::mmt_framework::params::ParamDoc { name: #name, unit: #unit, range: #range, doc: #doc }
        }
    });
    let preflight = preflight.map(|m| {
        quote! {
            fn preflight(&self) -> ::core::result::Result<(), ::std::string::String> { Self::#m(self) }
        }
    });
    let impedance = impedance.map(|m| {
        quote! {
            fn impedance(&self) -> ::core::option::Option<::mmt_framework::rendering::Coupling> { Self::#m(self) }
        }
    });
    let plays_scenario = plays_scenario.then(|| quote! { const PLAYS_SCENARIO: bool = true; });
    let ty = &input.ident;
    let (impl_generics, ty_generics, where_clause) = input.generics.split_for_impl();
    Ok(quote! {
        impl #impl_generics ::mmt_framework::params::PluginConfig for #ty #ty_generics #where_clause {
            const PARAMS: &'static [::mmt_framework::params::ParamDoc] = &[#(#entries),*];
            #plays_scenario
            #preflight
            #impedance
        }
    })
}

/// The documentation of one field, or None for a field serde skips.
fn field_doc(field: &syn::Field) -> syn::Result<Option<FieldDoc>> {
    let ident = field.ident.as_ref().expect("named field");
    let mut name = ident.to_string();
    let mut check = None;
    let mut skipped = false;
    for attr in field.attrs.iter().filter(|a| a.path().is_ident("serde")) {
        attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("skip") || meta.path.is_ident("skip_deserializing") {
                skipped = true;
            } else if meta.path.is_ident("rename") {
                name = meta.value()?.parse::<LitStr>()?.value();
            } else if meta.path.is_ident("deserialize_with") {
                let path = meta.value()?.parse::<LitStr>()?.value();
                check = path.rsplit("::").next().map(str::to_string);
            } else if meta.input.peek(syn::Token![=]) {
                // Another `key = value` (default = "...", with = "..."): not ours.
                let _: syn::Expr = meta.value()?.parse()?;
            }
            Ok(())
        })?;
    }
    if skipped {
        return Ok(None);
    }
    let (mut unit, mut range) = (None, None);
    for attr in field.attrs.iter().filter(|a| a.path().is_ident("param")) {
        attr.parse_nested_meta(|meta| {
            let value = meta.value()?.parse::<LitStr>()?.value();
            if meta.path.is_ident("unit") {
                unit = Some(value);
            } else if meta.path.is_ident("range") {
                range = Some(value);
            } else {
                return Err(meta.error("expected `unit` or `range`"));
            }
            Ok(())
        })?;
    }
    let unit = unit.ok_or_else(|| {
        Error::new_spanned(
            ident,
            format!(
                "parameter `{name}` needs its SI unit: #[param(unit = \"...\")] (\"-\" for none)"
            ),
        )
    })?;
    let range = match range.or_else(|| check.as_deref().and_then(range_of_check).map(str::to_string)) {
        Some(r) => r,
        None => {
            return Err(Error::new_spanned(
                ident,
                format!("parameter `{name}` needs its allowed values: #[param(range = \"...\")], or a range check from mmt_framework::check in #[serde(deserialize_with = ...)]"),
            ))
        }
    };
    let doc = first_paragraph(&field.attrs).ok_or_else(|| {
        Error::new_spanned(
            ident,
            format!("parameter `{name}` needs a doc comment: its first paragraph is what `mmt plugins` shows"),
        )
    })?;
    Ok(Some(FieldDoc {
        name,
        unit,
        range,
        doc: presented(&doc),
    }))
}

/// The first paragraph of a doc comment, its lines joined with spaces.
fn first_paragraph(attrs: &[syn::Attribute]) -> Option<String> {
    let mut lines = Vec::new();
    for attr in attrs.iter().filter(|a| a.path().is_ident("doc")) {
        let syn::Meta::NameValue(nv) = &attr.meta else {
            continue;
        };
        let syn::Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Str(s),
            ..
        }) = &nv.value
        else {
            continue;
        };
        let line = s.value().trim().to_string();
        if line.is_empty() {
            if lines.is_empty() {
                continue;
            }
            break;
        }
        lines.push(line);
    }
    (!lines.is_empty()).then(|| lines.join(" "))
}

/// A doc sentence as `mmt plugins` lists it: as written, without a final period.
fn presented(doc: &str) -> String {
    doc.strip_suffix('.').unwrap_or(doc).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_doc_sentence_is_listed_as_written_without_its_period() {
        assert_eq!(
            presented("Mass rendered before any estimate."),
            "Mass rendered before any estimate"
        );
        assert_eq!(presented("Δ of §4.6.1: height"), "Δ of §4.6.1: height");
    }

    #[test]
    fn the_known_range_checks_have_their_ranges() {
        assert_eq!(range_of_check("non_negative"), Some("[0, inf)"));
        assert_eq!(range_of_check("forgetting_factor"), Some("(0, 1]"));
        assert_eq!(range_of_check("mine"), None);
    }

    #[test]
    fn a_field_without_a_unit_or_a_range_is_refused_with_what_to_write() {
        let input: DeriveInput = syn::parse_quote! {
            struct C {
                /// A gain.
                #[serde(deserialize_with = "check::positive")]
                gain: f64,
            }
        };
        let e = expand(&input).unwrap_err().to_string();
        assert!(e.contains("needs its SI unit"), "{e}");
        let input: DeriveInput = syn::parse_quote! {
            struct C {
                /// A mode.
                #[param(unit = "-")]
                mode: Mode,
            }
        };
        let e = expand(&input).unwrap_err().to_string();
        assert!(e.contains("needs its allowed values"), "{e}");
        let input: DeriveInput = syn::parse_quote! {
            struct C {
                /// Mass rendered before any estimate, kg.
                ///
                /// More about it.
                #[param(unit = "kg")]
                #[serde(deserialize_with = "check::non_negative")]
                mass: f64,
                #[serde(skip)]
                cache: u8,
            }
        };
        let out = expand(&input).unwrap().to_string();
        assert!(
            out.contains("\"Mass rendered before any estimate, kg\""),
            "{out}"
        );
        assert!(
            out.contains("\"[0, inf)\"") && !out.contains("cache"),
            "{out}"
        );
    }
}
