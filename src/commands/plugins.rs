//! `mmt plugins [--load LIB] [--json]`: list every registered kind.

use super::{builtin_registry, Failure};
use mmt_framework::registry::{descriptions, KindDescription, FAMILY_NAMES};
use std::fmt::Write;
use std::path::PathBuf;

/// The JSON form's schema name; its version changes when a field's meaning does.
const JSON_SCHEMA: &str = "mmt-plugins/1";

pub fn run(libraries: &[PathBuf], json: bool) -> Result<(), Failure> {
    let mut registry = builtin_registry()?;
    for lib in libraries {
        registry.load_library(lib).map_err(|e| Failure {
            message: format!("error: {e}"),
            code: 2,
        })?;
    }
    if json {
        let document = serde_json::json!({
            "schema": JSON_SCHEMA,
            "mmt_version": env!("CARGO_PKG_VERSION"),
            "framework_version": mmt_framework::FRAMEWORK_VERSION,
            "kinds": descriptions(&registry),
        });
        let text = serde_json::to_string_pretty(&document).map_err(|e| Failure {
            message: format!("error: the listing does not serialise: {e}"),
            code: 1,
        })?;
        println!("{text}");
    } else {
        print!("{}", listing(&descriptions(&registry)));
    }
    Ok(())
}

/// The text form: each family's kinds with their parameters, units, ranges
/// and defaults, families in the registry's order.
fn listing(kinds: &[KindDescription]) -> String {
    let mut out = String::new();
    for name in FAMILY_NAMES {
        let _ = writeln!(out, "{name} kinds:");
        let mut any = false;
        for k in kinds.iter().filter(|k| k.family == *name) {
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
