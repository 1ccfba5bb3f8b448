//! What every command that owns an output directory shares (`sp120 study run`, `sp120 tune`):
//! one writer at a time, the directory's listing without the lock, the removal of a command's
//! own files and nothing else (`--force`), CSV cells quoted and split, and a digest of the
//! inputs a directory's rows came from.
//!
//! The lock is an advisory lock (`flock`) on `DIR/.sp120-study.lock`, holding the writer's pid
//! so that a second one is told whose it is. It dies with its process, so a killed run never
//! leaves a directory locked; the file itself stays, since removing it would race with the next
//! writer opening it.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read as _, Seek as _, Write as _};
use std::path::{Path, PathBuf};

/// The lock file's name inside an output directory.
pub const LOCK_FILE: &str = ".sp120-study.lock";

/// What to do with an output directory that already holds something.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutMode {
    /// Refuse a directory that is not empty.
    #[default]
    Fresh,
    /// Continue the same work: refuse another's, redo what is bad or missing.
    Resume,
    /// Replace what the command wrote there (its own files only).
    Force,
}

/// Why an output directory could not be locked, listed or cleared.
#[derive(Debug, thiserror::Error)]
pub enum OutDirError {
    /// A file of the directory could not be opened, read, written or removed.
    #[error("{what} {}", path.display())]
    Io {
        /// What was being done.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Another process is writing the directory.
    #[error("{} is held by another sp120 process{}: wait for it to finish or stop it", path.display(), pid.map_or_else(String::new, |p| format!(" (pid {p})")))]
    Locked {
        /// The lock file.
        path: PathBuf,
        /// The holder's pid, as it wrote it.
        pid: Option<u32>,
    },
}

fn io(what: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> OutDirError {
    let path = path.to_path_buf();
    move |source| OutDirError::Io { what, path, source }
}

/// A held lock; released when dropped.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
}

/// The pid a holder wrote into the lock file, if it is readable.
fn holder(file: &mut File) -> Option<u32> {
    let mut text = String::new();
    file.rewind().ok()?;
    file.read_to_string(&mut text).ok()?;
    text.trim().parse().ok()
}

impl DirLock {
    /// The exclusive lock of `dir` (which must exist), for a writer; refused, naming the
    /// holder's pid, while another process holds it.
    pub fn exclusive(dir: &Path) -> Result<Self, OutDirError> {
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io("opening the lock", &path))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                return Err(OutDirError::Locked {
                    path,
                    pid: holder(&mut file),
                })
            }
            Err(TryLockError::Error(e)) => return Err(io("locking", &path)(e)),
        }
        file.set_len(0).map_err(io("writing the lock", &path))?;
        file.rewind().map_err(io("writing the lock", &path))?;
        writeln!(file, "{}", std::process::id()).map_err(io("writing the lock", &path))?;
        Ok(Self { _file: file })
    }

    /// A shared lock of `dir` for a reader, refused while a writer holds it; `None` when the
    /// directory has never had a writer (no lock file), so a read-only directory reads.
    pub fn shared(dir: &Path) -> Result<Option<Self>, OutDirError> {
        let path = dir.join(LOCK_FILE);
        let mut file = match File::open(&path) {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io("opening the lock", &path)(e)),
        };
        match file.try_lock_shared() {
            Ok(()) => Ok(Some(Self { _file: file })),
            Err(TryLockError::WouldBlock) => Err(OutDirError::Locked {
                pid: holder(&mut file),
                path,
            }),
            Err(TryLockError::Error(e)) => Err(io("locking", &path)(e)),
        }
    }
}

/// The names in `dir` but its lock, sorted.
pub fn entries(dir: &Path) -> Result<Vec<String>, OutDirError> {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io("listing", dir))? {
        let name = entry
            .map_err(io("listing", dir))?
            .file_name()
            .to_string_lossy()
            .into_owned();
        if name != LOCK_FILE {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

/// Removes from `dir` the entries of `names` that `is_own` says the command wrote (files or
/// directories), and nothing else.
pub fn clear(
    dir: &Path,
    names: &[String],
    is_own: impl Fn(&str) -> bool,
) -> Result<(), OutDirError> {
    for name in names.iter().filter(|n| is_own(n)) {
        let path = dir.join(name);
        let removed = if path.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        removed.map_err(io("removing", &path))?;
    }
    Ok(())
}

/// A CSV cell, quoted when it holds a comma or a quote; a line break becomes a space, so that
/// a row is one line.
pub fn quote(text: &str) -> String {
    let one_line = text.replace(['\n', '\r'], " ");
    if one_line.contains([',', '"']) {
        format!("\"{}\"", one_line.replace('"', "\"\""))
    } else {
        one_line
    }
}

/// CSV cells, with the quoting [`quote`] writes.
pub fn split(line: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                if let Some(s) = cells.last_mut() {
                    s.push('"');
                }
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(String::new()),
            (c, _) => {
                if let Some(s) = cells.last_mut() {
                    s.push(c);
                }
            }
        }
    }
    cells
}

/// The FNV-1a offset basis, the hash of nothing.
pub const FNV1A_BASIS: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a, 64 bits, of `bytes` continuing from `hash` ([`FNV1A_BASIS`] to start): a change
/// detector for the inputs a directory's rows came from, not a defence against a forger.
pub fn fnv1a(bytes: impl IntoIterator<Item = u8>, mut hash: u64) -> u64 {
    for b in bytes {
        hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    hash
}

/// Dotted keys where two JSON values differ (`at` the path so far, "" at the top), as "`key` is
/// A here, B given"; two strings naming the same existing file are the same (a spec given by
/// another relative path resolves to other spellings).
pub fn json_differences(
    at: &str,
    a: &serde_json::Value,
    b: &serde_json::Value,
    out: &mut Vec<String>,
) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for key in x.keys().chain(y.keys().filter(|k| !x.contains_key(*k))) {
                let path = if at.is_empty() {
                    key.clone()
                } else {
                    format!("{at}.{key}")
                };
                json_differences(
                    &path,
                    x.get(key).unwrap_or(&Value::Null),
                    y.get(key).unwrap_or(&Value::Null),
                    out,
                );
            }
        }
        (Value::String(x), Value::String(y)) if x != y => {
            let same_file = match (std::fs::canonicalize(x), std::fs::canonicalize(y)) {
                (Ok(p), Ok(q)) => p == q,
                _ => false,
            };
            if !same_file {
                out.push(format!("`{at}` is {a} here, {b} given"));
            }
        }
        _ if a != b => out.push(format!("`{at}` is {a} here, {b} given")),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_its_published_test_vectors() {
        // From the FNV reference (draft-eastlake-fnv), 64-bit FNV-1a.
        assert_eq!(fnv1a(*b"", FNV1A_BASIS), FNV1A_BASIS);
        assert_eq!(fnv1a(*b"a", FNV1A_BASIS), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(*b"foobar", FNV1A_BASIS), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn a_differing_key_is_named_by_its_dotted_path() {
        let a =
            serde_json::json!({"servo": {"force_limit_n": 700.0, "kp": 1.0}, "run": {"name": "x"}});
        let b =
            serde_json::json!({"servo": {"force_limit_n": 800.0, "kp": 1.0}, "run": {"name": "x"}});
        let mut out = Vec::new();
        json_differences("", &a, &b, &mut out);
        assert_eq!(out, ["`servo.force_limit_n` is 700.0 here, 800.0 given"]);
    }

    #[test]
    fn quoted_cells_split_as_written() {
        let cells = ["plain", "a,b", "say \"hi\"", ""];
        let line: Vec<String> = cells.iter().map(|c| quote(c)).collect();
        assert_eq!(split(&line.join(",")), cells);
    }
}
