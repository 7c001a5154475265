//! One trial: an environment run for a time and seed.

use crate::summary::Summary;
use mmt_framework::config::{self, diagnostic::ConfigError};
use mmt_framework::record::TickRecord;
use mmt_framework::registry::Registry;
use mmt_framework::runtime::{Execution, Run, Sites};
use std::path::{Path, PathBuf};

/// Why a trial did not produce a summary.
#[derive(Debug)]
pub enum TrialError {
    /// The environment (or scenario) did not load; the located diagnostic.
    Config(Box<ConfigError>),
    /// The runtime could not be built from it.
    Build(String),
}

impl std::fmt::Display for TrialError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TrialError::Config(e) => f.write_str(&e.render()),
            TrialError::Build(e) => write!(f, "cannot build the run: {e}"),
        }
    }
}

impl std::error::Error for TrialError {}

/// A run to summarise: an environment file, and optionally another
/// scenario, seed or duration than the file's.
#[derive(Clone, Debug)]
pub struct Trial {
    env: PathBuf,
    scenario: Option<PathBuf>,
    seed: Option<u64>,
    seconds: Option<f64>,
}

impl Trial {
    /// A trial of the environment file at `env` as it is.
    pub fn new(env: impl AsRef<Path>) -> Self {
        Trial {
            env: env.as_ref().to_path_buf(),
            scenario: None,
            seed: None,
            seconds: None,
        }
    }

    /// Runs the scenario of the file at `scenario` (a file with a `scenario`
    /// section, such as `environments/scenarios/touch_table.ron`) instead
    /// of the environment's own.
    pub fn scenario(mut self, scenario: impl AsRef<Path>) -> Self {
        self.scenario = Some(scenario.as_ref().to_path_buf());
        self
    }

    /// Overrides `run.seed`.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = Some(seed);
        self
    }

    /// Stops after `seconds` of simulated time even if the scenario goes on
    /// (default: to the scenario's end, at most ten minutes).
    pub fn seconds(mut self, seconds: f64) -> Self {
        self.seconds = Some(seconds);
        self
    }

    /// Loads the environment (and its plugins) into `registry`, runs it and
    /// summarises the run. A plugin panic or driver fault does not fail the
    /// trial: the run ends in its safe state and the summary's `stop` says why.
    pub fn run(&self, registry: &mut Registry) -> Result<Summary, TrialError> {
        let (env, _) = self.run_records(registry)?;
        Ok(env)
    }

    /// Like [`Trial::run`], also handing back every tick record.
    pub fn run_records(
        &self,
        registry: &mut Registry,
    ) -> Result<(Summary, Vec<TickRecord>), TrialError> {
        let mut env = match &self.scenario {
            None => config::load(&self.env, registry),
            Some(scenario) => {
                // A later include's scenario replaces the environment's.
                let text = format!(
                    "Environment(include: [{:?}, {:?}])",
                    absolute(&self.env).display().to_string(),
                    absolute(scenario).display().to_string()
                );
                let top = absolute(&self.env).with_extension("with-scenario.ron");
                config::load_str(&top, &text, registry)
            }
        }
        .map_err(|e| TrialError::Config(Box::new(e)))?;
        if let Some(seed) = self.seed {
            env.run.seed = seed;
        }
        let run = Run::build(&env, registry, Sites::Both)
            .map_err(|e| TrialError::Build(e.to_string()))?;
        let max_ticks = (self.seconds.unwrap_or(600.0) * env.run.rate_hz).round() as usize;
        let mut records = Vec::with_capacity(max_ticks.min(1 << 20));
        let started = std::time::Instant::now();
        let execution = Execution::Virtual {
            max_ticks: max_ticks as u64,
        };
        let done = run.execute(execution, &mut |r| {
            records.push(r);
            true
        });
        let stop = done.stop.map(|s| s.to_string());
        let wall = started.elapsed().as_secs_f64();
        let name = self
            .env
            .file_stem()
            .map_or_else(|| "trial".into(), |s| s.to_string_lossy().into_owned());
        let summary = Summary::of(&name, &env, registry, &records, wall, stop);
        Ok((summary, records))
    }
}

fn absolute(p: &Path) -> PathBuf {
    p.canonicalize().unwrap_or_else(|_| p.to_path_buf())
}
