//! `mmt plugins [--load LIB]`: list every registered kind.

use super::{builtin_registry, Failure};
use std::path::PathBuf;

pub fn run(libraries: &[PathBuf]) -> Result<(), Failure> {
    let mut registry = builtin_registry()?;
    for lib in libraries {
        registry.load_library(lib).map_err(|e| Failure {
            message: format!("error: {e}"),
            code: 2,
        })?;
    }
    print!("{}", mmt_framework::registry::describe(&registry));
    Ok(())
}
