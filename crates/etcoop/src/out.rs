//! Output files and streams: every file is written under a temporary name in its directory and
//! renamed into place (an interrupted run never leaves a truncated file), files a previous run
//! left that this run does not write are removed (`remove_stale`), and stdout errors end the
//! command cleanly (a closed pipe quietly, other errors with exit 1, never a panic).
//!
//! Every output path goes through [`check_file`] (absent or a regular file; a device node, a
//! symbolic link, a directory, a FIFO is refused with exit 2) and every output directory through
//! [`check_dir`]; the commands call [`check_outputs`] with all their files before they start, and
//! [`atomic`] checks again before it writes. [`create_new`] writes a file that must not exist
//! yet (the key file of `keygen`): complete or not at all.
use std::fmt;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// A failure to write an output (file or stdout): exit code 1, not an input error.
#[derive(Debug)]
pub struct OutputError {
    /// What was being written.
    pub what: String,
    /// The I/O error.
    pub source: io::Error,
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "writing {}: {}", self.what, self.source)
    }
}

impl std::error::Error for OutputError {}

impl OutputError {
    fn new(what: impl Into<String>, source: io::Error) -> Self {
        OutputError {
            what: what.into(),
            source,
        }
    }
    /// stdout was closed by the reader (`| head`): end quietly.
    pub fn is_broken_pipe(&self) -> bool {
        self.what == "stdout" && self.source.kind() == io::ErrorKind::BrokenPipe
    }
}

/// Write `text` to stdout and flush.
pub fn stdout(text: &str) -> Result<(), OutputError> {
    let mut o = io::stdout().lock();
    o.write_all(text.as_bytes())
        .and_then(|_| o.flush())
        .map_err(|e| OutputError::new("stdout", e))
}

/// A line on stderr; a failure to write it is ignored (there is nowhere left to report it).
#[macro_export]
macro_rules! note {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// What a path is, for an error message: "a directory", "a symbolic link", …
fn kind_name(ft: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO";
        }
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    if ft.is_symlink() {
        "a symbolic link"
    } else if ft.is_dir() {
        "a directory"
    } else if ft.is_file() {
        "a regular file"
    } else {
        "not a regular file"
    }
}

/// An output path that is refused before anything is written: a file to be replaced that is
/// not a regular file (a device, a symbolic link, a directory, a FIFO, a socket), or an output
/// directory that is not a directory. An input error (exit 2), not an [`OutputError`].
#[derive(Debug)]
pub struct TargetError {
    /// The path.
    pub path: String,
    /// What it is ("a character device", …).
    pub is: &'static str,
    /// What it should be ("a regular file", "a directory").
    pub expected: &'static str,
}

impl fmt::Display for TargetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: is {}, not {} (an output is only written over {} or where nothing exists)",
            self.path, self.is, self.expected, self.expected
        )
    }
}

impl std::error::Error for TargetError {}

/// The one rule for every output file: `path` must be absent or a regular file (not followed
/// if it is a symbolic link). A device node, a symbolic link, a directory, a FIFO or a socket
/// is refused, so that renaming a finished file into place never replaces one.
pub fn check_file(path: &Path) -> Result<(), TargetError> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_file() => Ok(()),
        Ok(m) => Err(TargetError {
            path: path.display().to_string(),
            is: kind_name(&m.file_type()),
            expected: "a regular file",
        }),
        Err(_) => Ok(()),
    }
}

/// An output directory given by the user (`--out DIR`): absent (it is created) or a directory,
/// also through a symbolic link.
pub fn check_dir(dir: &Path) -> Result<(), TargetError> {
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(m) => Err(TargetError {
            path: dir.display().to_string(),
            is: kind_name(&m.file_type()),
            expected: "a directory",
        }),
        // A dangling symbolic link is refused too (create_dir_all would fail on it).
        Err(_) => match std::fs::symlink_metadata(dir) {
            Ok(m) => Err(TargetError {
                path: dir.display().to_string(),
                is: if m.file_type().is_symlink() {
                    "a dangling symbolic link"
                } else {
                    kind_name(&m.file_type())
                },
                expected: "a directory",
            }),
            Err(_) => Ok(()),
        },
    }
}

/// Check a command's outputs before it starts: `dir` by [`check_dir`], then each of `names`
/// (paths relative to `dir`, e.g. `runs/case1/trace.csv`) by [`check_file`], with every
/// directory between `dir` and the file absent or a real directory (not a symbolic link).
pub fn check_outputs(dir: &Path, names: &[&str]) -> Result<(), TargetError> {
    check_dir(dir)?;
    for n in names {
        let rel = Path::new(n);
        let mut p = dir.to_path_buf();
        let parts: Vec<_> = rel.components().collect();
        for (i, c) in parts.iter().enumerate() {
            p.push(c);
            if i + 1 == parts.len() {
                check_file(&p)?;
            } else if let Ok(m) = std::fs::symlink_metadata(&p) {
                if !m.file_type().is_dir() {
                    return Err(TargetError {
                        path: p.display().to_string(),
                        is: kind_name(&m.file_type()),
                        expected: "a directory",
                    });
                }
            }
        }
    }
    Ok(())
}

fn temp_of(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Create `dir` (and parents); an existing `dir` must be a directory ([`check_dir`], exit 2).
pub fn create_dir(dir: &Path) -> anyhow::Result<()> {
    check_dir(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| OutputError::new(dir.display().to_string(), e).into())
}

/// Remove `tmp` if something is there (a file or a symbolic link a previous process left); a
/// missing one is fine.
fn clear_temp(tmp: &Path) -> Result<(), OutputError> {
    match std::fs::remove_file(tmp) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(OutputError::new(tmp.display().to_string(), e)),
    }
}

/// Produce `path` through `render(temporary path)`, then rename it into place. `path` must be
/// absent or a regular file ([`check_file`], exit 2). On failure the temporary file is removed
/// and `path` keeps its previous content.
pub fn atomic<F>(path: &Path, render: F) -> anyhow::Result<()>
where
    F: FnOnce(&Path) -> anyhow::Result<()>,
{
    check_file(path)?;
    let tmp = temp_of(path);
    clear_temp(&tmp)?;
    let res = render(&tmp)
        .map_err(|e| match e.downcast::<OutputError>() {
            Ok(o) => o.into(),
            Err(e) => OutputError::new(
                path.display().to_string(),
                io::Error::other(format!("{e:#}")),
            )
            .into(),
        })
        .and_then(|_| {
            std::fs::rename(&tmp, path)
                .map_err(|e| OutputError::new(path.display().to_string(), e).into())
        });
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res
}

/// The write buffer of [`write_with`]: 64 KiB, so a 6.28 s trace (≈ 400 kB) goes out in 7
/// `write` calls instead of 49 (measured: `strace -c`).
const WRITE_BUFFER: usize = 1 << 16;

/// Write `path` from a writer callback (buffered), atomically.
pub fn write_with<F>(path: &Path, f: F) -> anyhow::Result<()>
where
    F: FnOnce(&mut io::BufWriter<std::fs::File>) -> io::Result<()>,
{
    atomic(path, |tmp| {
        let what = || path.display().to_string();
        // `create_new`: never follows a symbolic link planted at the temporary name.
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(tmp)
            .map_err(|e| OutputError::new(what(), e))?;
        let mut w = io::BufWriter::with_capacity(WRITE_BUFFER, file);
        f(&mut w)
            .and_then(|_| w.flush())
            .and_then(|_| w.get_ref().sync_data())
            .map_err(|e| OutputError::new(what(), e))?;
        Ok(())
    })
}

/// Write `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> anyhow::Result<()> {
    write_with(path, |w| w.write_all(bytes.as_ref()))
}

/// Create `path` with `bytes`, complete or not at all: the file must not exist (anything there,
/// a 0-byte file included, is exit 2 and left alone). The bytes go to a temporary file in the
/// same directory, created with `mode` (Unix permissions, from the start) and synced, which is
/// then hard-linked to `path` (the link fails if `path` appeared meanwhile: never overwrites)
/// and removed. A failure to write (a full disk) is an [`OutputError`] (exit 1) and leaves
/// nothing behind.
pub fn create_new(path: &Path, bytes: &[u8], mode: u32) -> anyhow::Result<()> {
    let exists = |is: &'static str| {
        anyhow::anyhow!(
            "{}: already exists ({is}); it is never overwritten, remove it or choose another name",
            path.display()
        )
    };
    if let Ok(m) = std::fs::symlink_metadata(path) {
        return Err(exists(kind_name(&m.file_type())));
    }
    let what = || path.display().to_string();
    let tmp = temp_of(path);
    clear_temp(&tmp)?;
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(mode);
    }
    #[cfg(not(unix))]
    let _ = mode;
    let res = o
        .open(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|_| f.sync_all()))
        .map_err(|e| anyhow::Error::from(OutputError::new(what(), e)))
        .and_then(|_| match std::fs::hard_link(&tmp, path) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Err(exists("created meanwhile")),
            Err(e) => Err(OutputError::new(what(), e).into()),
        });
    let _ = std::fs::remove_file(&tmp);
    res?;
    // The new directory entry on disk too (best effort: not every file system syncs a directory).
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// Remove the files `names` (relative to `dir`) that a previous run may have left; a missing
/// file is fine.
pub fn remove_stale(dir: &Path, names: &[&str]) -> Result<(), OutputError> {
    for n in names {
        let p = dir.join(n);
        match std::fs::remove_file(&p) {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(OutputError::new(
                    format!("removing stale {}", p.display()),
                    e,
                ))
            }
        }
    }
    Ok(())
}
