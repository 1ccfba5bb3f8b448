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

/// How `dest` is written.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Target {
    /// A regular file, or none yet: written beside this path (symbolic links resolved, so a
    /// link keeps pointing at the new file) and renamed onto it.
    Replace(PathBuf),
    /// A character device, FIFO or socket, or anything under /dev or /proc (`/dev/stdout`):
    /// a rename would replace the node itself, so the finished bytes are written to it.
    Stream,
}

/// At most this many links are followed (as the kernel's own limit).
const MAX_LINKS: usize = 40;

fn target(dest: &Path) -> Result<Target, AtomicWriteError> {
    use std::os::unix::fs::FileTypeExt as _;

    let fail = |reason: String| AtomicWriteError {
        path: dest.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidInput, reason),
    };
    if dest.starts_with("/dev") || dest.starts_with("/proc") {
        return Ok(Target::Stream);
    }
    // Follow the links by hand: the target of a dangling one is where the file goes.
    let mut path = dest.to_path_buf();
    for _ in 0..MAX_LINKS {
        let meta = match std::fs::symlink_metadata(&path) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Target::Replace(path)),
            Err(source) => {
                return Err(AtomicWriteError {
                    path: dest.to_path_buf(),
                    source,
                })
            }
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            let link = std::fs::read_link(&path).map_err(|source| AtomicWriteError {
                path: dest.to_path_buf(),
                source,
            })?;
            path = parent(&path).join(link);
            if path.starts_with("/dev") || path.starts_with("/proc") {
                return Ok(Target::Stream);
            }
        } else if kind.is_file() {
            return Ok(Target::Replace(path));
        } else if kind.is_char_device() || kind.is_fifo() || kind.is_socket() {
            return Ok(Target::Stream);
        } else if kind.is_dir() {
            return Err(fail(format!("{} is a directory", path.display())));
        } else {
            return Err(fail(format!(
                "{} is a block device: refusing to write over it",
                path.display()
            )));
        }
    }
    Err(fail(format!("more than {MAX_LINKS} symbolic links")))
}

/// A temporary path for `dest`: `.NAME.PID-N.tmp` followed by `dest`'s extension (some writers
/// pick the format by it), unique within this process, beside the file that `dest` names
/// (through its links), or in the temporary directory when `dest` is a device, FIFO or
/// `/dev/stdout`. The directory must exist. Temporaries that a killed sp120 left beside it are
/// removed.
pub fn temp_path(dest: &Path) -> Result<PathBuf, AtomicWriteError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let fail = |reason: String| AtomicWriteError {
        path: dest.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidInput, reason),
    };
    let (dir, name) = match target(dest)? {
        Target::Replace(file) => {
            let dir = parent(&file);
            if !dir.is_dir() {
                return Err(fail(format!("directory {} does not exist", dir.display())));
            }
            let name = file
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .ok_or_else(|| fail("not a file name".into()))?;
            (dir, name)
        }
        Target::Stream => (std::env::temp_dir(), "sp120-stream".to_owned()),
    };
    let ext = dest
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    sweep_stale(&dir, &name, &ext);
    let unique = COUNTER.fetch_add(1, Ordering::Relaxed);
    Ok(dir.join(format!(".{name}.{}-{unique}.tmp{ext}", std::process::id())))
}

/// Removes `.NAME.PID-N.tmpEXT` files in `dir` whose process is gone (a SIGKILL, a power cut):
/// nothing else would. Only where /proc tells which processes live.
fn sweep_stale(dir: &Path, name: &str, ext: &str) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let prefix = format!(".{name}.");
    let suffix = format!(".tmp{ext}");
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(middle) = file
            .to_str()
            .and_then(|f| f.strip_prefix(&prefix))
            .and_then(|f| f.strip_suffix(&suffix))
        else {
            continue;
        };
        let Some(pid) = middle
            .split_once('-')
            .and_then(|(pid, n)| n.parse::<u64>().ok().and(pid.parse::<u32>().ok()))
        else {
            continue;
        };
        if !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Moves the finished `tmp` onto `dest` (renamed onto the file it names, or copied into a
/// device or FIFO); `tmp` is gone afterwards, whatever happened.
pub fn commit(tmp: &Path, dest: &Path) -> Result<(), AtomicWriteError> {
    let fail = |source| {
        let _ = std::fs::remove_file(tmp);
        AtomicWriteError {
            path: dest.to_path_buf(),
            source,
        }
    };
    match target(dest) {
        Ok(Target::Replace(file)) => std::fs::rename(tmp, file).map_err(fail),
        Ok(Target::Stream) => {
            let copied = std::fs::File::open(tmp).and_then(|mut from| {
                let mut to = std::fs::OpenOptions::new().write(true).open(dest)?;
                std::io::copy(&mut from, &mut to)?;
                std::io::Write::flush(&mut to)
            });
            let _ = std::fs::remove_file(tmp);
            copied.map_err(|source| AtomicWriteError {
                path: dest.to_path_buf(),
                source,
            })
        }
        Err(e) => {
            let _ = std::fs::remove_file(tmp);
            Err(e)
        }
    }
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

/// Writes `value` as pretty-printed JSON to `dest` atomically; a value that does not
/// serialise is an error (its cause kept) and leaves nothing written, never an empty file.
pub fn write_json<T: serde::Serialize + ?Sized>(
    dest: &Path,
    value: &T,
) -> Result<(), AtomicWriteError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| AtomicWriteError {
        path: dest.to_path_buf(),
        source: std::io::Error::from(e),
    })?;
    write(dest, text.as_bytes())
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
    fn a_value_json_cannot_hold_is_an_error_naming_the_file_and_writes_nothing() {
        let dir = scratch("json");
        let dest = dir.join("baseline.json");
        std::fs::write(&dest, "the old baseline").unwrap();
        // JSON object keys must be strings: a map keyed by pairs does not serialise.
        let bad: std::collections::BTreeMap<(u8, u8), u8> = [((1, 2), 3)].into();
        let e = write_json(&dest, &bad).unwrap_err();
        assert_eq!(e.path, dest);
        assert!(
            e.source.to_string().contains("key must be a string"),
            "{}",
            e.source
        );
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "the old baseline");
        assert!(leftovers(&dir).is_empty());
        write_json(&dest, &[1, 2]).unwrap();
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "[\n  1,\n  2\n]");
        std::fs::remove_dir_all(&dir).unwrap();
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
    fn a_symlink_keeps_pointing_at_the_new_file() {
        let dir = scratch("link");
        let real = dir.join("real.json");
        write(&real, b"old").unwrap();
        let link = dir.join("link.json");
        std::os::unix::fs::symlink("real.json", &link).unwrap();
        write(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        // A dangling link: the file is created where it points.
        let dangling = dir.join("dangling.json");
        std::os::unix::fs::symlink("made.json", &dangling).unwrap();
        write(&dangling, b"made").unwrap();
        assert_eq!(std::fs::read(dir.join("made.json")).unwrap(), b"made");
        assert!(leftovers(&dir).is_empty());
    }

    #[test]
    fn devices_are_written_through_not_replaced() {
        write(Path::new("/dev/null"), b"gone").unwrap();
        let meta = std::fs::metadata("/dev/null").unwrap();
        assert!(std::os::unix::fs::FileTypeExt::is_char_device(
            &meta.file_type()
        ));
        // /dev/full refuses every write: the error names it, and the node stays.
        if Path::new("/dev/full").exists() {
            let e = write(Path::new("/dev/full"), b"x").unwrap_err();
            assert!(e.to_string().contains("/dev/full"), "{e}");
            let meta = std::fs::metadata("/dev/full").unwrap();
            assert!(std::os::unix::fs::FileTypeExt::is_char_device(
                &meta.file_type()
            ));
        }
    }

    #[test]
    fn a_directory_is_refused_by_name() {
        let dir = scratch("dir");
        let e = write(&dir, b"x").unwrap_err();
        assert!(e.source.to_string().contains("is a directory"), "{e}");
    }

    #[test]
    fn a_dead_process_s_temporary_is_swept() {
        let dir = scratch("sweep");
        // PID 4194304 is above Linux's largest (2^22): no process has it.
        let stale = dir.join(".out.json.4194304-0.tmp.json");
        let live = dir.join(format!(".out.json.{}-99.tmp.json", std::process::id()));
        std::fs::write(&stale, b"half").unwrap();
        std::fs::write(&live, b"mine").unwrap();
        write(&dir.join("out.json"), b"x").unwrap();
        assert!(!stale.exists());
        assert!(live.exists(), "a live process's temporary is left alone");
    }

    #[test]
    fn a_missing_directory_is_named() {
        let e = temp_path(Path::new("/nonexistent-sp120-dir/x.rrd")).unwrap_err();
        assert!(e.to_string().contains("x.rrd"), "{e}");
        assert!(e.source.to_string().contains("does not exist"));
    }
}
