//! The zenoh link's configuration, as written in an environment file.

use mmt_framework::{check, params::PluginConfig};
use serde::{Deserialize, Serialize};

/// How a site's Zenoh session joins the network.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// Peer to peer: the two sites connect directly (one listens, the other
    /// connects).
    Peer,
    /// Through a Zenoh router at the `connect` endpoints.
    Client,
}

/// One site's Zenoh endpoints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Endpoints {
    /// Peer or client.
    #[serde(default = "peer")]
    pub mode: Mode,
    /// Endpoints to listen on, e.g. `tcp/0.0.0.0:7447`.
    #[serde(default)]
    pub listen: Vec<String>,
    /// Endpoints to connect to, e.g. `tcp/192.168.1.20:7447`.
    #[serde(default)]
    pub connect: Vec<String>,
}

fn peer() -> Mode {
    Mode::Peer
}

impl Endpoints {
    /// Refuses Zenoh's TLS transport, with the reason and what to use.
    fn validate(&self, site: &str) -> Result<(), String> {
        match self.listen.iter().chain(&self.connect).find(|e| e.starts_with("tls/")) {
            Some(endpoint) => Err(format!(
                "{site}: endpoint `{endpoint}`: Zenoh's TLS transports are not offered, because zenoh-link-tls reads and writes one rustls stream from two tasks at once (eclipse-zenoh/zenoh#2557), which aborted an operator process here after 31 s of 1 kHz traffic; use `tcp/…`: the link encrypts and authenticates every frame itself (ChaCha20-Poly1305 under a per-session key)"
            )),
            None => Ok(()),
        }
    }
}

/// Config of the `zenoh` link.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, PluginConfig)]
#[plugin_config(preflight = check_preflight)]
#[serde(default, deny_unknown_fields)]
pub struct ZenohLinkConfig {
    /// Key prefix mmt/<session>/ so that two rigs on one network do not mix.
    ///
    /// Session name: the key prefix `mmt/<session>/…`, so that two rigs on
    /// one network do not mix. Letters, digits, `-` and `_`.
    #[param(unit = "-", range = "[A-Za-z0-9_-]+")]
    pub session: String,
    /// Shared key file (hex, >= 32 bytes, `mmt keygen`); each run derives a
    /// fresh session key from it that encrypts and authenticates every frame.
    ///
    /// File holding the shared key (hexadecimal, ≥ 32 bytes; `mmt keygen`),
    /// relative to the working directory. Never the environment file.
    #[param(unit = "-", range = "path")]
    pub key_file: String,
    /// The operator's Zenoh endpoints (mode Peer or Client).
    ///
    /// The operator's machine (`--site local`).
    #[param(unit = "-", range = "(mode, listen, connect)")]
    pub local: Endpoints,
    /// The robot's Zenoh endpoints.
    ///
    /// The robot's machine (`--site remote`).
    #[param(unit = "-", range = "(mode, listen, connect)")]
    pub remote: Endpoints,
    /// Longest wait to reach or bind the endpoints.
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::positive")]
    pub connect_timeout_s: f64,
    /// Added one-way delay in each direction.
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::non_negative")]
    pub one_way_s: f64,
    /// Added uniform jitter in [0, jitter_s].
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::non_negative")]
    pub jitter_s: f64,
    /// Probability that a message is dropped on purpose.
    #[param(unit = "-")]
    #[serde(deserialize_with = "check::probability")]
    pub loss: f64,
    /// Drop a message later than the fastest one-way time seen by more than
    /// this.
    ///
    /// A message whose one-way time exceeds the fastest seen by more than
    /// this is dropped as late, s.
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::positive")]
    pub stale_after_s: f64,
    /// The local site's heartbeat period while it sends no command.
    ///
    /// The local site sends a heartbeat when it has sent nothing for this
    /// long (the clutch held), s.
    #[param(unit = "s")]
    #[serde(deserialize_with = "check::positive")]
    pub heartbeat_s: f64,
}

impl Default for ZenohLinkConfig {
    fn default() -> Self {
        ZenohLinkConfig {
            session: "mmt".into(),
            key_file: String::new(),
            local: Endpoints {
                mode: Mode::Peer,
                listen: Vec::new(),
                connect: vec!["tcp/127.0.0.1:7447".into()],
            },
            remote: Endpoints {
                mode: Mode::Peer,
                listen: vec!["tcp/127.0.0.1:7447".into()],
                connect: Vec::new(),
            },
            connect_timeout_s: 5.0,
            one_way_s: 0.0,
            jitter_s: 0.0,
            loss: 0.0,
            stale_after_s: 0.25,
            heartbeat_s: 0.01,
        }
    }
}

impl ZenohLinkConfig {
    /// Both sites on this machine: the remote end listens on `port` of the
    /// loopback interface and the local end connects to it; session
    /// `session`, key in `key_file`, everything else the default.
    pub fn loopback(session: &str, key_file: &str, port: u16) -> Self {
        let endpoint = vec![format!("tcp/127.0.0.1:{port}")];
        ZenohLinkConfig {
            session: session.into(),
            key_file: key_file.into(),
            local: Endpoints {
                mode: Mode::Peer,
                listen: Vec::new(),
                connect: endpoint.clone(),
            },
            remote: Endpoints {
                mode: Mode::Peer,
                listen: endpoint,
                connect: Vec::new(),
            },
            ..Default::default()
        }
    }

    /// Checks what serde cannot: the session name and the key file's name.
    pub fn validate(&self) -> Result<(), String> {
        if self.session.is_empty()
            || !self
                .session
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(format!(
                "session `{}`: use letters, digits, `-` and `_` only (it becomes the key prefix mmt/<session>/)",
                self.session
            ));
        }
        if self.key_file.is_empty() {
            return Err("key_file is not set: the remote site accepts commands only from a local site holding the same key (write one with `mmt keygen FILE` and copy it to both machines)".into());
        }
        self.local.validate("local")?;
        self.remote.validate("remote")
    }
}

impl ZenohLinkConfig {
    /// The session name, and the key file: it must exist and hold a key
    /// (found by `mmt check`, not by the run).
    fn check_preflight(&self) -> Result<(), String> {
        self.validate()?;
        mmt_framework::link_key::read_key(std::path::Path::new(&self.key_file)).map(|_| ())
    }
}
