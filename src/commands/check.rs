//! `mmt check ENV.ron`: validate and print the resolved environment.

use super::{builtin_registry, Failure};
use std::path::Path;

pub fn run(env: &Path) -> Result<(), Failure> {
    let mut registry = builtin_registry()?;
    let environment = mmt_framework::config::load(env, &mut registry)?;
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
    Ok(())
}
