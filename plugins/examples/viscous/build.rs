//! The example's deliberately broken builds, for the host's tests
//! (`tests/shared_object.rs`): `MMT_EXAMPLE_FAULT` at build time selects at
//! most one. They are a build-time option and not cargo features because
//! they exclude each other (a library has one declaration) and features
//! must be additive (`--all-features` builds the sound library).
//!
//! - `abi-mismatch`: a declaration for another plugin ABI and framework
//!   version, which the host must refuse before calling anything;
//! - `panic-on-load`: an init that panics, which the host must contain;
//! - `panic-on-tick`: a submodel that panics in its 100th regression, which
//!   the runtime must contain (safe state, error, readable log).

const FAULTS: [&str; 3] = ["abi-mismatch", "panic-on-load", "panic-on-tick"];

fn main() {
    println!("cargo::rerun-if-env-changed=MMT_EXAMPLE_FAULT");
    println!("cargo::rustc-check-cfg=cfg(fault, values(\"abi_mismatch\", \"panic_on_load\", \"panic_on_tick\"))");
    let fault = std::env::var("MMT_EXAMPLE_FAULT").unwrap_or_default();
    if fault.is_empty() {
        return;
    }
    if !FAULTS.contains(&fault.as_str()) {
        panic!(
            "MMT_EXAMPLE_FAULT={fault} is not one of {}",
            FAULTS.join(", ")
        );
    }
    println!("cargo::rustc-cfg=fault=\"{}\"", fault.replace('-', "_"));
}
