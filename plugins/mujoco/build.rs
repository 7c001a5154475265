//! With the `mujoco` feature, the MuJoCo library's folder (see `.ci/mujoco`
//! and `.cargo/config.toml`) becomes the run path of this crate's tests and
//! benches, so they find the wheel's `libmujoco.so` with nothing set.
//! The `mmt` binary gets the same from the root's build script.

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_some() {
        if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
            println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
        }
    }
}
