//! A fresh franka-sim (the independent FCI implementation on PyPI) per
//! test, on a loopback port of its own. `.ci/franka-sim-venv` installs it;
//! `MMT_FRANKA_SIM_PYTHON` names another interpreter that has it.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{mpsc, Mutex, MutexGuard};
use std::time::Duration;

/// How the simulated control box is set up.
#[derive(Clone, Copy, Default)]
pub struct Options {
    /// Abort on communication-constraint and motion-limit violations, as a
    /// real control box does.
    pub enforce: bool,
    /// Lower the robot's torque-rate threshold to this, Nm/s.
    pub torque_rate_limit: Option<f64>,
}

/// A running franka-sim; killed when dropped.
pub struct SimServer {
    child: Child,
    /// `127.0.0.1:<port>`.
    pub address: String,
    /// Its own log (see `sim_log`).
    log: Option<PathBuf>,
    /// One simulator at a time: each steps its physics at 1 kHz on a core
    /// of its own, and two on a 2-core machine starve each other's state
    /// streams (a communication-constraint abort, not a driver fault).
    _one_at_a_time: MutexGuard<'static, ()>,
}

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The workspace root (this file is included by the franka crate's tests
/// and by the root package's).
fn workspace() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .find(|d| d.join("Cargo.lock").exists())
        .unwrap_or(&here)
        .to_path_buf()
}

/// The Python that has franka-sim.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("MMT_FRANKA_SIM_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = workspace().join("target/franka-sim/venv/bin/python");
    assert!(
        venv.exists(),
        "franka-sim is not installed: run `bash .ci/franka-sim-venv` (a pinned franka-sim in target/franka-sim/venv), or set MMT_FRANKA_SIM_PYTHON to a Python that has franka-sim 1.1.7"
    );
    venv
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

impl SimServer {
    /// Starts a simulator and waits until it listens.
    pub fn start(options: Options) -> SimServer {
        let guard = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
        let port = free_port();
        let log = sim_log();
        let mut command = Command::new(python());
        command
            .arg(workspace().join("plugins/franka/sim/serve.py"))
            .args(["--port", &port.to_string()])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(log.as_ref().map_or_else(Stdio::null, |(_, file)| {
                file.try_clone().map_or_else(|_| Stdio::null(), Stdio::from)
            }));
        if options.enforce {
            command.arg("--enforce");
        }
        if let Some(limit) = options.torque_rate_limit {
            command.args(["--torque-rate-limit", &limit.to_string()]);
        }
        let mut child = command.spawn().expect("cannot start franka-sim");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if line.starts_with("ready") {
                    let _ = tx.send(());
                }
            }
        });
        if rx.recv_timeout(Duration::from_secs(90)).is_err() {
            let _ = child.kill();
            panic!("franka-sim did not start within 90 s");
        }
        SimServer {
            child,
            address: format!("127.0.0.1:{port}"),
            log: log.map(|(path, _)| path),
            _one_at_a_time: guard,
        }
    }

    /// The slowest pace the simulator reported, as a fraction of real time:
    /// franka-sim warns every 5 s while its physics cannot keep 1 kHz (a
    /// loaded 2-core machine), and then sends its states that much further
    /// apart. 1.0 when it never warned.
    #[allow(dead_code)] // The franka crate's own tests judge no pace.
    pub fn slowest_pace(&self) -> f64 {
        let text = (self.log.as_ref())
            .and_then(|p| std::fs::read_to_string(p).ok())
            .unwrap_or_default();
        text.lines()
            .filter_map(|l| {
                let after = l.split("simulation running at ").nth(1)?;
                after.split('x').next()?.trim().parse::<f64>().ok()
            })
            .fold(1.0, f64::min)
    }

    /// Kills the simulator (a control box that dies mid-run).
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for SimServer {
    fn drop(&mut self) {
        self.kill();
    }
}

/// The simulator's own log, kept for a failing test's reader: its path
/// and the open file.
fn sim_log() -> Option<(PathBuf, std::fs::File)> {
    let dir = workspace().join("target/franka-sim/logs");
    let _ = std::fs::create_dir_all(&dir);
    let name = format!(
        "{}-{}.log",
        std::thread::current()
            .name()
            .unwrap_or("sim")
            .replace("::", "-"),
        std::process::id()
    );
    let path = dir.join(name);
    let file = std::fs::File::create(&path).ok()?;
    Some((path, file))
}
