//! `mmt check ENV.ron`: validate and print the resolved environment.

use super::{builtin_registry, Failure};
use std::path::Path;

pub fn run(env: &Path) -> Result<(), Failure> {
    let mut registry = builtin_registry()?;
    let environment = mmt_framework::config::load(env, &mut registry)?;
    println!("{}", environment.to_ron());
    Ok(())
}
