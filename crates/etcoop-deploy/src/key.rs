//! The pre-shared key file: exactly 64 hexadecimal digits (32 bytes, either case), optionally
//! surrounded by ASCII whitespace (a final newline), nothing else. On Unix the file must not be
//! accessible by group or others (mode `& 0o077 == 0`, e.g. 0600 or 0400) and must be a regular
//! file; otherwise it is refused. [`write_key_file`] creates one from the operating system's
//! random source with mode 0600 (it never overwrites a file).
use crate::error::DeployError;
use std::io::{Read as _, Write};
use std::path::Path;

/// A 32-byte pre-shared key (its `Debug` never prints the bytes).
#[derive(Clone, PartialEq, Eq)]
pub struct Key(pub [u8; 32]);

impl std::fmt::Debug for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Key(redacted)")
    }
}

fn key_error(path: &Path, reason: impl Into<String>) -> DeployError {
    DeployError::Key {
        path: path.display().to_string(),
        reason: reason.into(),
    }
}

/// Parse the text of a key file.
pub fn parse_key(text: &[u8]) -> Result<[u8; 32], String> {
    let t = text.trim_ascii();
    if t.len() != 64 {
        return Err(format!(
            "expected 64 hexadecimal digits (32 bytes), found {} characters",
            t.len()
        ));
    }
    let mut k = [0u8; 32];
    for (i, pair) in t.chunks_exact(2).enumerate() {
        let hex = |c: u8| (c as char).to_digit(16);
        match (hex(pair[0]), hex(pair[1])) {
            (Some(h), Some(l)) => k[i] = (h * 16 + l) as u8,
            _ => {
                return Err(format!(
                    "character {} is not a hexadecimal digit",
                    2 * i + 1
                ))
            }
        }
    }
    Ok(k)
}

/// Read and check a key file.
pub fn read_key_file(path: &Path) -> Result<Key, DeployError> {
    let meta = std::fs::metadata(path).map_err(|e| key_error(path, e.to_string()))?;
    if !meta.is_file() {
        return Err(key_error(path, "not a regular file"));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = meta.permissions().mode() & 0o777;
        if mode & 0o077 != 0 {
            return Err(key_error(
                path,
                format!(
                    "accessible by group or others (mode {mode:04o}); run `chmod 600 {}`",
                    path.display()
                ),
            ));
        }
    }
    if meta.len() > 4096 {
        return Err(key_error(path, "larger than 4096 bytes"));
    }
    // Bounded whatever happens between the check and the read (a file that grows meanwhile).
    let mut text = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| std::io::Read::take(f, 4097).read_to_end(&mut text))
        .map_err(|e| key_error(path, e.to_string()))?;
    if text.len() > 4096 {
        return Err(key_error(path, "larger than 4096 bytes"));
    }
    parse_key(&text).map(Key).map_err(|r| key_error(path, r))
}

/// 64 lower-case hex digits of `k`.
pub fn to_hex(k: &[u8; 32]) -> String {
    k.iter().map(|b| format!("{b:02x}")).collect()
}

/// Create `path` with a fresh random key (mode 0600; an existing file is an error).
pub fn write_key_file(path: &Path) -> Result<(), DeployError> {
    let mut k = [0u8; 32];
    getrandom::fill(&mut k).map_err(|e| DeployError::Random(e.to_string()))?;
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(0o600);
    }
    let mut f = o.open(path).map_err(|e| key_error(path, e.to_string()))?;
    f.write_all(format!("{}\n", to_hex(&k)).as_bytes())
        .and_then(|_| f.sync_all())
        .map_err(|e| key_error(path, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_accepts_hex_with_whitespace_and_refuses_the_rest() {
        let hex = "00112233445566778899aabbccddeeffFFEEDDCCBBAA99887766554433221100";
        let k = parse_key(format!("  {hex}\n").as_bytes()).unwrap();
        assert_eq!(k[0], 0x00);
        assert_eq!(k[1], 0x11);
        assert_eq!(k[16], 0xff);
        assert_eq!(k[31], 0x00);
        assert!(parse_key(&hex.as_bytes()[..62]).is_err());
        assert!(parse_key(format!("{hex}00").as_bytes()).is_err());
        let mut bad = hex.to_string();
        bad.replace_range(10..11, "g");
        assert!(parse_key(bad.as_bytes())
            .unwrap_err()
            .contains("character 11"));
        assert!(parse_key("é".repeat(32).as_bytes()).is_err());
    }

    #[test]
    fn written_key_reads_back_and_loose_permissions_are_refused() {
        let dir = std::env::temp_dir().join(format!("etcoop-key-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("k");
        write_key_file(&p).unwrap();
        let k = read_key_file(&p).unwrap();
        assert_eq!(format!("{k:?}"), "Key(redacted)");
        assert!(write_key_file(&p).is_err(), "never overwrites");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert_eq!(
                std::fs::metadata(&p).unwrap().permissions().mode() & 0o777,
                0o600
            );
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o644)).unwrap();
            let e = read_key_file(&p).unwrap_err().to_string();
            assert!(e.contains("group or others") && e.contains("0644"), "{e}");
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o400)).unwrap();
            assert_eq!(read_key_file(&p).unwrap(), k);
        }
        assert!(read_key_file(&dir).is_err());
        assert!(read_key_file(&dir.join("missing")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
