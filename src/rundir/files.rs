//! Crash-safe file writing: whole files go through [`crate::atomic`]; logs are appended one complete record per write and can be cut back to a known
//! length when a run resumes.

use super::error::DirError;
use std::fs::{self, File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` atomically ([`crate::atomic::write`]): readers see the old file
/// or the new one, never a mix.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), DirError> {
    crate::atomic::write(path, bytes).map_err(|e| DirError::io("write", path, e))
}

pub fn create_dir_all(path: &Path) -> Result<(), DirError> {
    fs::create_dir_all(path).map_err(|e| DirError::io("create directory", path, e))
}

/// An append-only log file. Every `append` is one complete record (a CSV row, a JSON line)
/// written with a single call, so an interrupted process leaves at most one partial
/// trailing record, which [`AppendLog::open_at`] cuts away on resume.
pub struct AppendLog {
    file: File,
    path: PathBuf,
    len: u64,
}

impl AppendLog {
    /// Create a new log holding `header` (may be empty). Fails if the file exists.
    pub fn create(path: &Path, header: &[u8]) -> Result<AppendLog, DirError> {
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| DirError::io("create", path, e))?;
        let mut log = AppendLog {
            file,
            path: path.to_path_buf(),
            len: 0,
        };
        if !header.is_empty() {
            log.append(header)?;
        }
        Ok(log)
    }

    /// Check, without changing anything, that `path` can be resumed at `len` bytes: it
    /// exists, is at least that long and starts with `header`.
    pub fn check_at(path: &Path, header: &[u8], len: u64) -> Result<(), DirError> {
        Self::open_checked(path, header, len).map(|_| ())
    }

    /// Open an existing log for appending after cutting it back to `len` bytes (the length
    /// recorded by the checkpoint being resumed). Fails if the file is shorter than that, or
    /// if it does not start with `header`.
    pub fn open_at(path: &Path, header: &[u8], len: u64) -> Result<AppendLog, DirError> {
        Self::open_checked(path, header, len)?.cut_to(len)
    }

    fn open_checked(path: &Path, header: &[u8], len: u64) -> Result<AppendLog, DirError> {
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|e| DirError::io("open", path, e))?;
        let actual = file
            .metadata()
            .map_err(|e| DirError::io("read", path, e))?
            .len();
        if actual < len {
            return Err(DirError::Resume {
                dir: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
                what: format!(
                    "{} holds {actual} bytes but the checkpoint expects at least {len}; \
                     the log was truncated or replaced",
                    path.display()
                ),
            });
        }
        let mut start = vec![0u8; header.len()];
        file.read_exact(&mut start)
            .map_err(|e| DirError::io("read", path, e))?;
        if start != header {
            return Err(DirError::Resume {
                dir: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
                what: format!("{} does not start with the expected header", path.display()),
            });
        }
        Ok(AppendLog {
            file,
            path: path.to_path_buf(),
            len: actual,
        })
    }

    fn cut_to(mut self, len: u64) -> Result<AppendLog, DirError> {
        if self.len != len {
            self.file
                .set_len(len)
                .map_err(|e| DirError::io("truncate", &self.path, e))?;
            self.len = len;
        }
        self.file
            .seek(SeekFrom::Start(len))
            .map_err(|e| DirError::io("seek", &self.path, e))?;
        Ok(self)
    }

    /// Append one complete record.
    pub fn append(&mut self, record: &[u8]) -> Result<(), DirError> {
        if let Err(e) = self.file.write_all(record).and_then(|_| self.file.flush()) {
            // Put the file back to its last complete record so that it stays parseable.
            let _ = self.file.set_len(self.len);
            let _ = self.file.seek(SeekFrom::Start(self.len));
            return Err(DirError::io("append to", &self.path, e));
        }
        self.len += record.len() as u64;
        Ok(())
    }

    /// Bytes of complete records written so far.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Make the records durable (called before a checkpoint records `len`).
    pub fn sync(&self) -> Result<(), DirError> {
        self.file
            .sync_data()
            .map_err(|e| DirError::io("sync", &self.path, e))
    }
}

/// SHA-256 of a byte string, lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_at_cuts_back_to_the_checkpointed_length() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("log.csv");
        let mut log = AppendLog::create(&p, b"a,b\n").unwrap();
        log.append(b"1,2\n").unwrap();
        let mark = log.len();
        log.append(b"3,4\n").unwrap();
        log.append(b"5,").unwrap(); // a partial record, as a crash could leave
        drop(log);
        let mut log = AppendLog::open_at(&p, b"a,b\n", mark).unwrap();
        log.append(b"7,8\n").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "a,b\n1,2\n7,8\n");
    }

    #[test]
    fn open_at_refuses_a_shorter_or_foreign_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("log.csv");
        fs::write(&p, "a,b\n").unwrap();
        assert!(matches!(
            AppendLog::open_at(&p, b"a,b\n", 10),
            Err(DirError::Resume { .. })
        ));
        assert!(matches!(
            AppendLog::open_at(&p, b"x,y\n", 4),
            Err(DirError::Resume { .. })
        ));
        assert!(fs::read_to_string(&p).unwrap() == "a,b\n", "nothing lost");
    }

    #[test]
    fn a_failed_append_leaves_the_file_complete() {
        // /dev/full accepts opens and refuses every write with ENOSPC.
        let full = Path::new("/dev/full");
        if !full.exists() {
            return;
        }
        let file = OpenOptions::new().write(true).open(full).unwrap();
        let mut log = AppendLog {
            file,
            path: full.to_path_buf(),
            len: 0,
        };
        let err = log.append(b"row\n").unwrap_err().to_string();
        assert!(err.contains("/dev/full"), "{err}");
        assert_eq!(log.len(), 0);
    }

    #[test]
    fn atomic_write_replaces_whole_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary left"
        );
        let bad = dir.path().join("no/such/dir/x.json");
        assert!(write_atomic(&bad, b"x").is_err());
    }
}
