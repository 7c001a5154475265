//! Records the compiler version, which a shared-object plugin must match (the
//! Rust ABI is only stable within one compiler release), and a fingerprint of
//! the framework's source: a plugin built against a framework whose types
//! changed shape under the same version number (fields of `RemoteSample`
//! swapped) loaded and computed nonsense.
use std::path::{Path, PathBuf};
use std::process::Command;

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// FNV-1a, 64 bits: a fingerprint, not a defence against a forger.
fn fnv1a(hash: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *hash ^= u64::from(*b);
        *hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

fn main() {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = Command::new(rustc)
        .arg("--version")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|| "unknown rustc".into());
    println!("cargo:rustc-env=MMT_RUSTC_VERSION={version}");
    println!("cargo:rerun-if-env-changed=RUSTC");

    // The code of every source file, comments and indentation left out so
    // that a documentation edit does not refuse every plugin.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    // The plugin API is its own crate but part of the same contract: a plugin
    // sees its types first.
    sources(&root.join("src"), &mut files);
    sources(&root.join("plugin-api/src"), &mut files);
    files.sort();
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    for f in &files {
        let rel = f.strip_prefix(root).unwrap_or(f);
        fnv1a(&mut hash, rel.to_string_lossy().as_bytes());
        let text = std::fs::read_to_string(f).unwrap_or_default();
        for line in text.lines().map(str::trim) {
            if line.is_empty() || line.starts_with("//") {
                continue;
            }
            fnv1a(&mut hash, line.as_bytes());
            fnv1a(&mut hash, b"\n");
        }
    }
    println!("cargo:rustc-env=MMT_SOURCE_FINGERPRINT={hash:016x}");
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=plugin-api/src");
}
