//! Output files and streams: every file is written under a temporary name in its directory and
//! renamed into place (an interrupted run never leaves a truncated file), files a previous run
//! left that this run does not write are removed (`remove_stale`), and stdout errors end the
//! command cleanly (a closed pipe quietly, other errors with exit 1, never a panic).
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

fn temp_of(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Create `dir` (and parents).
pub fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| OutputError::new(dir.display().to_string(), e))
}

/// Produce `path` through `render(temporary path)`, then rename it into place. On failure the
/// temporary file is removed and `path` keeps its previous content.
pub fn atomic<F>(path: &Path, render: F) -> anyhow::Result<()>
where
    F: FnOnce(&Path) -> anyhow::Result<()>,
{
    let tmp = temp_of(path);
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
        let file = std::fs::File::create(tmp).map_err(|e| OutputError::new(what(), e))?;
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
