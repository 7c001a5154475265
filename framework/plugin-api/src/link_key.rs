//! The shared key that authenticates the local site to the remote one over
//! a link between processes: a file apart from the environment
//! file (which is committed and shared), written by `mmt keygen` and copied
//! to both machines by hand. Links that cross a network read it with
//! [`read_key`] and tag every message with it.

use std::path::Path;

/// Shortest key accepted, bytes (HMAC-SHA256's block-strength key).
pub const MIN_KEY_BYTES: usize = 32;

/// Reads the key in `path`: hexadecimal digits (whitespace ignored), at
/// least [`MIN_KEY_BYTES`] bytes. A file readable by group or others gets
/// a warning in the returned notes.
pub fn read_key(path: &Path) -> Result<(Vec<u8>, Vec<String>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        format!(
            "cannot read the link key file `{}`: {e} (create one with `mmt keygen {}` and copy it to both machines)",
            path.display(),
            path.display()
        )
    })?;
    let digits: String = text.chars().filter(|c| !c.is_whitespace()).collect();
    let key = hex::decode(&digits).map_err(|e| {
        format!(
            "the link key file `{}` is not hexadecimal ({e}; write one with `mmt keygen`)",
            path.display()
        )
    })?;
    if key.len() < MIN_KEY_BYTES {
        return Err(format!(
            "the link key in `{}` has {} bytes, at least {MIN_KEY_BYTES} are needed (write one with `mmt keygen`)",
            path.display(),
            key.len()
        ));
    }
    let mut notes = Vec::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        if let Ok(m) = std::fs::metadata(path) {
            let mode = m.permissions().mode() & 0o777;
            if mode & 0o077 != 0 {
                notes.push(format!(
                    "warning: the link key file `{}` is readable by others (mode {mode:o}); chmod 600 it",
                    path.display()
                ));
            }
        }
    }
    Ok((key, notes))
}

/// A new random key of [`MIN_KEY_BYTES`] bytes from the operating
/// system's generator, as hexadecimal text.
pub fn new_key_hex() -> Result<String, String> {
    use rand::TryRngCore;
    let mut key = [0u8; MIN_KEY_BYTES];
    rand::rngs::OsRng
        .try_fill_bytes(&mut key)
        .map_err(|e| format!("the operating system's random generator failed: {e}"))?;
    Ok(hex::encode(key) + "\n")
}

/// Writes a new key to `path` with mode 0600, creating its folder (mode
/// 0700) if it has none; refuses to overwrite.
pub fn write_new_key(path: &Path) -> Result<(), String> {
    use std::io::Write;
    if let Some(dir) = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty() && !d.exists())
    {
        let mut builder = std::fs::DirBuilder::new();
        builder.recursive(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::DirBuilderExt;
            builder.mode(0o700);
        }
        builder
            .create(dir)
            .map_err(|e| format!("cannot create the folder `{}`: {e}", dir.display()))?;
    }
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.mode(0o600);
    }
    let mut file = options
        .open(path)
        .map_err(|e| format!("cannot create `{}`: {e}", path.display()))?;
    file.write_all(new_key_hex()?.as_bytes())
        .map_err(|e| format!("cannot write `{}`: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_key_reads_back_and_bad_files_say_why() {
        let dir = std::env::temp_dir().join(format!("mmt-key-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("link.key");
        let _ = std::fs::remove_file(&path);
        write_new_key(&path).unwrap();
        let (key, notes) = read_key(&path).unwrap();
        assert_eq!(key.len(), MIN_KEY_BYTES);
        assert!(notes.is_empty(), "{notes:?}");
        assert!(write_new_key(&path).unwrap_err().contains("cannot create"));
        let short = dir.join("short.key");
        std::fs::write(&short, "abcd").unwrap();
        assert!(read_key(&short)
            .unwrap_err()
            .contains("2 bytes, at least 32"));
        std::fs::write(&short, "xyz!").unwrap();
        assert!(read_key(&short).unwrap_err().contains("not hexadecimal"));
        std::fs::write(&short, "abc").unwrap();
        let odd = read_key(&short).unwrap_err();
        assert!(
            odd.contains("not hexadecimal (Odd number of digits"),
            "{odd}"
        );
        // Whitespace and case do not matter: the key written reads back.
        let text = std::fs::read_to_string(&path).unwrap();
        let spaced: String = text
            .trim()
            .to_uppercase()
            .chars()
            .flat_map(|c| [c, ' '])
            .collect();
        std::fs::write(&short, spaced).unwrap();
        assert_eq!(read_key(&short).unwrap().0, key);
        // A key in a folder that does not exist yet: the folder is made.
        let nested = dir.join("keys/lab/link.key");
        write_new_key(&nested).unwrap();
        assert_eq!(read_key(&nested).unwrap().0.len(), MIN_KEY_BYTES);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(dir.join("keys/lab"))
                .unwrap()
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o700, "{mode:o}");
        }
        let e = read_key(&dir.join("missing.key")).unwrap_err();
        assert!(e.contains("mmt keygen"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
