//! Atomic file replacement: a reader sees the old file or the complete new one, never a part.
//!
//! The data goes to `NAME.tmp` in the same directory, is flushed and `sync_all`ed, renamed over
//! `NAME`, and then the directory itself is fsynced so that the rename survives a crash
//! (`tempfile`'s `persist` does neither sync). The `.tmp` name is fixed, so two processes must
//! not write the same path at once; a `.tmp` left by a crash is overwritten by the next write and
//! ignored by the loaders (its extension is not `.obj` or `.ply`).

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary sibling `NAME.tmp` that [`write_atomic`] writes before renaming.
#[must_use]
pub fn tmp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Writes a file atomically: `fill` writes the content into a buffered writer on `NAME.tmp`,
/// which is then flushed, `sync_all`ed, renamed to `path`, and the directory fsynced.
///
/// On any error the temporary file is removed (best effort) and `path` is left as it was.
///
/// # Errors
/// The first I/O error, or the error returned by `fill`.
pub fn write_atomic<F>(path: &Path, fill: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    if path.file_name().is_none() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} does not name a file", path.display()),
        ));
    }
    let tmp = tmp_path(path);
    let result = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        fill(&mut w)?;
        persist(w, &tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Completes an atomic write whose content is in the buffered writer `w` on `tmp` (the
/// [`tmp_path`] of `path`): flushes it, `sync_all`s the file, renames `tmp` over `path` and
/// fsyncs the directory. For writers that stream into `tmp` themselves (the GIF encoder);
/// the caller removes `tmp` on error.
///
/// # Errors
/// The first I/O error.
pub fn persist(w: BufWriter<File>, tmp: &Path, path: &Path) -> io::Result<()> {
    let file = w.into_inner().map_err(io::IntoInnerError::into_error)?;
    file.sync_all()?;
    drop(file);
    fs::rename(tmp, path)?;
    sync_dir(path)
}

/// Writes `bytes` to `path` atomically; see [`write_atomic`].
///
/// # Errors
/// The first I/O error.
pub fn write_atomic_bytes(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// Fsyncs the directory holding `path`, so that a rename into it is durable.
#[cfg(unix)]
fn sync_dir(path: &Path) -> io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    File::open(dir)?.sync_all()
}

/// Directories cannot be opened for syncing on this platform; the rename is still atomic.
#[cfg(not(unix))]
fn sync_dir(_path: &Path) -> io::Result<()> {
    Ok(())
}
