//! `mmt`: the command-line front end of the model-mediated teleoperation runtime.
//!
//! Exit codes: 0 success, 2 invalid input (a malformed environment file, an
//! unknown kind, a plugin that cannot load), 1 internal error.

mod commands;
mod foxglove;
mod log;
mod log_messages;
mod plots;
mod recording;
mod ros2;
mod sweep_table;

use clap::{CommandFactory, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Model-mediated teleoperation for environments with changeable dynamics.
#[derive(Parser)]
#[command(name = "mmt", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate an environment file and print it resolved (includes merged,
    /// every default filled in) as RON.
    Check {
        /// The environment file.
        env: PathBuf,
        /// After the resolved environment, say which file each value
        /// written came from (as RON comments; a later file's section
        /// merges over an included one field by field, lists whole).
        #[arg(long)]
        explain: bool,
    },
    /// Run an environment (by default the simulated rig and its scripted
    /// operator) and write a run folder with report.md and report.json.
    Run {
        /// The environment file.
        env: PathBuf,
        /// The run folder (default: runs/<environment>-seed<seed>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an earlier result in the folder (without it, a default
        /// folder that holds one gives way to the next free folder, and a
        /// given one is refused).
        #[arg(long)]
        overwrite: bool,
        /// Override the environment's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Stop after this much simulated time, s.
        #[arg(long, default_value_t = 600.0)]
        max_seconds: f64,
        /// Pace the run in real time (wall clock, or the robot driver's own
        /// clock) and report deadline figures; otherwise as fast as possible.
        #[arg(long)]
        realtime: bool,
        /// With --realtime: ask for SCHED_FIFO at this priority (1-99).
        #[arg(long, value_name = "PRIORITY", value_parser = clap::value_parser!(i32).range(1..=99))]
        sched_fifo: Option<i32>,
        /// With --realtime: lock the process's memory (mlockall).
        #[arg(long)]
        lock_memory: bool,
        /// Run one site only, in real time, the other site being another
        /// process joined by the environment's link (e.g. `zenoh`): `local`
        /// on the operator's machine, `remote` on the robot's.
        #[arg(long, value_enum)]
        site: Option<SiteArg>,
        /// Serve the run live to Foxglove over its WebSocket protocol on
        /// ADDRESS (host:port; default 127.0.0.1:8765; port 0 picks one),
        /// e.g. with --realtime or on hardware.
        #[arg(long, value_name = "ADDRESS", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
        foxglove: Option<String>,
    },
    /// Write a new random key for the link between two machines (hex, mode
    /// 0600) into FILE; copy it to both machines and name it in the link's
    /// `key_file`.
    Keygen {
        /// The key file to create (it must not exist).
        file: PathBuf,
    },
    /// Print the JSON Schema of environment files: every section and field
    /// with its documentation and units (`mmt schema > mmt-environment.schema.json`).
    Schema,
    /// Print a shell completion script, e.g.
    /// `mmt completions bash > ~/.local/share/bash-completion/completions/mmt`.
    Completions {
        /// bash, zsh, fish, elvish or powershell.
        shell: clap_complete::Shell,
    },
    /// Run several environments (systems) and write a side-by-side report.
    Compare {
        /// The environment files, two or more.
        #[arg(required = true, num_args = 2..)]
        envs: Vec<PathBuf>,
        /// The output folder (default: runs/compare-<names>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an earlier result in the folder (without it, a default
        /// folder that holds one gives way to the next free folder, and a
        /// given one is refused).
        #[arg(long)]
        overwrite: bool,
        /// Override every environment's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Stop each run after this much simulated time, s.
        #[arg(long, default_value_t = 600.0)]
        max_seconds: f64,
    },
    /// Write a new plugin crate from a template: it builds as a shared object
    /// as generated, with its tests and an environment file that loads it.
    NewPlugin {
        /// The crate and kind name, e.g. `damped_inertia`.
        name: String,
        /// The plugin family: submodel, estimator, detector or policy.
        #[arg(long, default_value = "submodel")]
        family: String,
        /// Where to write it (default: ./NAME).
        #[arg(long)]
        dir: Option<PathBuf>,
        /// The mmt-framework crate to depend on (default: that of the
        /// checkout $MMT_SOURCE names, else of the checkout around the
        /// current folder, else of the one this mmt was built from).
        #[arg(long)]
        framework: Option<PathBuf>,
    },
    /// Run each system over a grid of one-way delays and seeds, in parallel,
    /// and write a table and plots of accuracy, C_t, NRMSE and force
    /// stability against delay.
    Sweep {
        /// The environment files (systems), one or more.
        #[arg(required_unless_present = "merge")]
        envs: Vec<PathBuf>,
        /// One-way delays, ms, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "0,50,100,250,500,1000")]
        delay: Vec<f64>,
        /// Seeds per system and delay (1..=N).
        #[arg(long, default_value_t = 3)]
        seeds: u64,
        /// The output folder (default: runs/sweep-<names>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an earlier result in the folder (without it, a default
        /// folder that holds one gives way to the next free folder, and a
        /// given one is refused).
        #[arg(long)]
        overwrite: bool,
        /// Stop each run after this much simulated time, s.
        #[arg(long, default_value_t = 600.0)]
        max_seconds: f64,
        /// Run only shard K of N of the grid (K/N, 1-based): every N-th run
        /// from the K-th, for a job array or GNU parallel; join the shards
        /// with --merge.
        #[arg(long, value_name = "K/N", conflicts_with = "merge")]
        shard: Option<commands::sweep_shard::Shard>,
        /// Merge the folders of a sweep's shards into the whole grid's
        /// tables and figures (written to --out, default: the first
        /// folder's name with -merged).
        #[arg(long, value_name = "DIR", num_args = 1.., conflicts_with_all = ["envs", "delay", "seeds", "max_seconds"])]
        merge: Vec<PathBuf>,
    },
    /// Feed a recorded run (log.mcap) through another system configuration,
    /// open loop, and write the same run folder as `run`.
    Replay {
        /// The recorded run's log.mcap.
        recording: PathBuf,
        /// The environment whose system scores the recording.
        #[arg(long)]
        env: PathBuf,
        /// The run folder (default: runs/replay-<recording>-through-<env>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an earlier result in the folder (without it, a default
        /// folder that holds one gives way to the next free folder, and a
        /// given one is refused).
        #[arg(long)]
        overwrite: bool,
    },
    /// Write a recorded run (log.mcap) as one CSV file per topic.
    Export {
        /// The recorded run's log.mcap.
        recording: PathBuf,
        /// The folder to write the CSV files into.
        #[arg(long, required_unless_present = "ros2")]
        csv: Option<PathBuf>,
        /// The folder to write a ROS 2 bag into (rosbag2's MCAP storage:
        /// WrenchStamped, PoseStamped, TwistStamped, /tf).
        #[arg(long)]
        ros2: Option<PathBuf>,
    },
    /// List every registered plugin kind with its parameters, units and defaults.
    Plugins {
        /// Shared-object plugins to load first.
        #[arg(long = "load", value_name = "LIB")]
        load: Vec<PathBuf>,
        /// Print JSON for tools (editors, scripts) instead of the listing.
        #[arg(long)]
        json: bool,
    },
}

/// `--site`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum SiteArg {
    /// The operator's site: haptic device, local model, switching policy.
    Local,
    /// The robot's site: robot, F/T sensor, estimators.
    Remote,
}

/// Ctrl-C and SIGTERM end a run in its safe state, with its log finished
/// and its report written (`runtime::interrupt`); a second one while it
/// does exits at once with 130.
fn handle_interrupts() {
    let flag = mmt_framework::runtime::interrupt::flag();
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let registered =
            signal_hook::flag::register_conditional_shutdown(signal, 130, flag.clone())
                .and_then(|_| signal_hook::flag::register(signal, flag.clone()));
        if let Err(e) = registered {
            eprintln!("warning: cannot handle signal {signal} ({e}): an interrupt will kill the run without its safe state");
        }
    }
}

fn main() -> ExitCode {
    handle_interrupts();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { env, explain } => commands::check::run(&env, explain),
        Command::Plugins { load, json } => commands::plugins::run(&load, json),
        Command::Sweep {
            envs,
            delay,
            seeds,
            out,
            overwrite,
            max_seconds,
            shard,
            merge,
        } => commands::sweep::run(&commands::sweep::SweepOptions {
            envs,
            delays_ms: delay,
            seeds,
            out,
            overwrite,
            max_seconds,
            shard,
            merge,
        }),
        Command::Replay {
            recording,
            env,
            out,
            overwrite,
        } => commands::replay::run(&commands::replay::ReplayOptions {
            recording,
            env,
            out,
            overwrite,
        }),
        Command::Export {
            recording,
            csv,
            ros2,
        } => commands::export::run(&commands::export::ExportOptions {
            recording,
            csv,
            ros2,
        }),
        Command::NewPlugin {
            name,
            family,
            dir,
            framework,
        } => commands::new_plugin::run(&commands::new_plugin::NewPluginOptions {
            name,
            family,
            dir,
            framework,
        }),
        Command::Compare {
            envs,
            out,
            overwrite,
            seed,
            max_seconds,
        } => commands::compare::run(&commands::compare::CompareOptions {
            envs,
            out,
            overwrite,
            seed,
            max_seconds,
        }),
        Command::Run {
            env,
            out,
            overwrite,
            seed,
            max_seconds,
            realtime,
            sched_fifo,
            lock_memory,
            site,
            foxglove,
        } => commands::run::run(&commands::session::RunOptions {
            env,
            out,
            overwrite,
            seed,
            max_seconds,
            realtime: (realtime || site.is_some()).then_some(commands::session::RealTime {
                sched_fifo,
                lock_memory,
            }),
            site: site.map(|s| match s {
                SiteArg::Local => commands::session::Site::Local,
                SiteArg::Remote => commands::session::Site::Remote,
            }),
            foxglove,
        }),
        Command::Schema => {
            let schema = mmt_framework::config::environment::environment_schema().to_value();
            match serde_json::to_string_pretty(&schema) {
                Ok(text) => {
                    println!("{text}");
                    Ok(())
                }
                Err(e) => Err(commands::Failure {
                    message: format!("internal error: {e}"),
                    code: 1,
                }),
            }
        }
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), "mmt", &mut std::io::stdout());
            Ok(())
        }
        Command::Keygen { file } => mmt_framework::link_key::write_new_key(&file)
            .map(|()| {
                println!(
                    "wrote a new link key to {}; copy it to the other machine",
                    file.display()
                )
            })
            .map_err(|e| commands::Failure {
                message: format!("error: {e}"),
                code: 2,
            }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("{}", failure.message);
            ExitCode::from(failure.code)
        }
    }
}
