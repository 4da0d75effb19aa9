//! Whole-file writes that a crash never leaves half done: the bytes go to a fresh temporary
//! file in the target's directory (its own unique name, so two files written at once never
//! share one), are flushed to disk, and the file is renamed over the target; on unix the
//! directory is then synced so that the rename itself survives a power cut. Readers see the
//! old file or the new one, never a mix; on failure the temporary is removed and the target
//! is untouched.
//!
//! Every module that writes whole files (run directories, checkpoints, learner files, sweep
//! layouts) goes through here.

use std::fs::File;
use std::io::{self, Write};
use std::path::Path;

/// Write `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_with(path, |file, _| file.write_all(bytes))
}

/// Write `path` atomically with `fill`, which gets the temporary file and its path (for
/// writers that open the file by name; they must write to that same path, not replace it).
pub fn write_with(
    path: &Path,
    fill: impl FnOnce(&mut File, &Path) -> io::Result<()>,
) -> io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::other("the path names no file"))?;
    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(name);
    prefix.push(".");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // tempfile creates 0600 files; these get what `File::create` gives (0666 less the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir)?;
    let tmp_path = tmp.path().to_path_buf();
    fill(tmp.as_file_mut(), &tmp_path)?;
    tmp.as_file_mut().flush()?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    sync_dir(dir)
}

/// Make the entries of `dir` (files created, renamed or removed in it) durable. A no-op
/// where directories cannot be opened as files (not unix).
pub fn sync_dir(dir: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn replaces_whole_files_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        write(&p, b"one").unwrap();
        write(&p, b"two").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(names(dir.path()), ["x.json"]);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_removes_the_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("state.json");
        write(&p, b"old").unwrap();
        let err = write_with(&p, |f, _| {
            f.write_all(b"half")?;
            Err(io::Error::other("disk on fire"))
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "disk on fire");
        assert_eq!(fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(names(dir.path()), ["state.json"]);
        assert!(write(&dir.path().join("no/such/dir/x.json"), b"x").is_err());
    }

    #[test]
    fn two_files_of_one_stem_never_share_a_temporary() {
        // learner.json and learner.safetensors were once both written through `learner.tmp`.
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("learner.json");
        let b = dir.path().join("learner.safetensors");
        write_with(&a, |fa, pa| {
            write_with(&b, |fb, pb| {
                assert_ne!(pa, pb);
                fb.write_all(b"tensors")
            })?;
            fa.write_all(b"meta")
        })
        .unwrap();
        assert_eq!(fs::read_to_string(&a).unwrap(), "meta");
        assert_eq!(fs::read_to_string(&b).unwrap(), "tensors");
        assert_eq!(names(dir.path()), ["learner.json", "learner.safetensors"]);
    }

    #[test]
    fn writers_that_open_by_name_write_the_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("w.bin");
        write_with(&p, |_, tmp| fs::write(tmp, b"by name")).unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "by name");
        assert_eq!(names(dir.path()), ["w.bin"]);
    }

    #[test]
    fn a_path_without_a_file_name_is_an_error() {
        assert!(write(Path::new(""), b"x").is_err());
        assert!(write(Path::new("/"), b"x").is_err());
    }

    #[cfg(unix)]
    #[test]
    fn files_get_the_usual_permissions_not_tempfile_s_0600() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let (ours, plain) = (dir.path().join("a"), dir.path().join("b"));
        write(&ours, b"x").unwrap();
        fs::write(&plain, b"x").unwrap();
        let mode = |p: &Path| fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&ours), mode(&plain));
    }
}
