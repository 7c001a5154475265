//! `mmt check ENV.ron [--explain]`: validate and print the resolved
//! environment, and with `--explain` the file each value came from.

use super::{builtin_registry, Failure};
use std::path::Path;

pub fn run(env: &Path, explain: bool) -> Result<(), Failure> {
    let mut registry = builtin_registry()?;
    let (environment, sources) = mmt_framework::config::load_with_sources(env, &mut registry)?;
    let problems = registry.preflight(&environment);
    if !problems.is_empty() {
        return Err(Failure {
            message: format!(
                "error: {} loads, but a run of it would fail:\n{}",
                env.display(),
                problems
                    .iter()
                    .map(|p| format!("  - {p}"))
                    .collect::<Vec<_>>()
                    .join("\n")
            ),
            code: 2,
        });
    }
    println!("{}", environment.to_ron());
    if explain {
        // RON comments, so that the output stays a loadable environment.
        println!("// Where each value was written (the last file to write it wins;");
        println!("// a list is replaced whole; every other value is a default):");
        let width = sources
            .origins
            .iter()
            .map(|(f, _)| f.len())
            .max()
            .unwrap_or(0);
        for (field, file) in &sources.origins {
            println!("//   {field:width$}  {}", file.display());
        }
    }
    Ok(())
}
