//! Files that appear whole or not at all: written to a temporary name beside the target and
//! renamed into place, so a reader never sees a half-written file and a failed write leaves
//! nothing behind. Every file the testbed writes (summaries, baselines, reports, plots,
//! recordings) goes through here.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A failed atomic write, naming the target.
#[derive(Debug, thiserror::Error)]
#[error("writing {}", path.display())]
pub struct AtomicWriteError {
    /// The file that was to be written.
    pub path: PathBuf,
    /// Why it failed.
    pub source: std::io::Error,
}

/// A temporary path beside `dest`: `.NAME.PID-N.tmp` followed by `dest`'s extension (some
/// writers pick the format by it), unique within this process. The directory must exist.
pub fn temp_path(dest: &Path) -> Result<PathBuf, AtomicWriteError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let fail = |reason: String| AtomicWriteError {
        path: dest.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidInput, reason),
    };
    let dir = parent(dest);
    if !dir.is_dir() {
        return Err(fail(format!("directory {} does not exist", dir.display())));
    }
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| fail("not a file name".into()))?;
    let unique = COUNTER.fetch_add(1, Ordering::Relaxed);
    let ext = dest
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    Ok(dir.join(format!(".{name}.{}-{unique}.tmp{ext}", std::process::id())))
}

/// Renames the finished `tmp` onto `dest`; on failure removes `tmp`.
pub fn commit(tmp: &Path, dest: &Path) -> Result<(), AtomicWriteError> {
    std::fs::rename(tmp, dest).map_err(|source| {
        let _ = std::fs::remove_file(tmp);
        AtomicWriteError {
            path: dest.to_path_buf(),
            source,
        }
    })
}

/// Writes `dest` through a temporary file with `fill`, which writes the temporary path; the
/// temporary file is removed whatever fails.
pub fn write_with<E>(dest: &Path, fill: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E>
where
    E: From<AtomicWriteError>,
{
    let tmp = temp_path(dest)?;
    match fill(&tmp) {
        Ok(()) => Ok(commit(&tmp, dest)?),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Writes `bytes` to `dest` atomically, creating its directory first.
pub fn write(dest: &Path, bytes: &[u8]) -> Result<(), AtomicWriteError> {
    let dir = parent(dest);
    std::fs::create_dir_all(&dir).map_err(|source| AtomicWriteError {
        path: dest.to_path_buf(),
        source,
    })?;
    write_with(dest, |tmp| {
        std::fs::write(tmp, bytes).map_err(|source| AtomicWriteError {
            path: dest.to_path_buf(),
            source,
        })
    })
}

fn parent(dest: &Path) -> PathBuf {
    match dest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sp120-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp"))
            .collect()
    }

    #[test]
    fn a_write_replaces_the_file_whole_and_leaves_no_temporary() {
        let dir = scratch("ok");
        let dest = dir.join("sub/out.json");
        write(&dest, b"one").unwrap();
        write(&dest, b"two").unwrap();
        assert_eq!(std::fs::read(&dest).unwrap(), b"two");
        assert!(leftovers(&dir.join("sub")).is_empty());
    }

    #[test]
    fn a_failed_fill_leaves_the_old_file_and_no_temporary() {
        let dir = scratch("fail");
        let dest = dir.join("out.png");
        write(&dest, b"old").unwrap();
        let r: Result<(), AtomicWriteError> = write_with(&dest, |tmp| {
            assert!(tmp.to_string_lossy().ends_with(".tmp.png"));
            std::fs::write(tmp, b"half").unwrap();
            Err(AtomicWriteError {
                path: dest.clone(),
                source: std::io::Error::other("encoder failed"),
            })
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&dest).unwrap(), b"old");
        assert!(leftovers(&dir).is_empty());
    }

    #[test]
    fn a_missing_directory_is_named() {
        let e = temp_path(Path::new("/nonexistent-sp120-dir/x.rrd")).unwrap_err();
        assert!(e.to_string().contains("x.rrd"), "{e}");
        assert!(e.source.to_string().contains("does not exist"));
    }
}
