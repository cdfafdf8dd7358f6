//! Every file smcplan writes (plans, reports, logs, figures, CSV) goes
//! through [`AtomicFile`], so that no reader ever sees half a file under its
//! final name: the bytes go to a hidden temporary file beside the target
//! (`.<name>.<random>.part`), which is synced and renamed into place when
//! complete. Dropping an [`AtomicFile`] without committing it (an error, a
//! panic, Ctrl-C) deletes the temporary file.
//!
//! The temporary file is created with mode 0666 less the process's umask, as
//! a shell redirect would create the target, so a finished file has the
//! ordinary permissions of its directory's user (0644 under umask 022)
//! instead of a temporary file's private 0600.

use std::fs::File;
use std::io::{self, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use tempfile::NamedTempFile;

/// A file being written that appears under its name only when complete
/// (see the module documentation).
#[derive(Debug)]
pub struct AtomicFile {
    tmp: NamedTempFile,
    path: PathBuf,
}

impl AtomicFile {
    /// Starts writing `path`; its directory must exist.
    pub fn create(path: &Path) -> io::Result<AtomicFile> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = path
            .file_name()
            .map_or_else(|| "out".to_string(), |s| s.to_string_lossy().into_owned());
        let prefix = format!(".{name}.");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".part");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // The kernel applies the umask to this mode when it creates the file.
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let tmp = builder.tempfile_in(&dir)?;
        Ok(AtomicFile {
            tmp,
            path: path.to_path_buf(),
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The temporary file, for writers that want a `File`.
    pub fn file_mut(&mut self) -> &mut File {
        self.tmp.as_file_mut()
    }

    /// Syncs the file and renames it over the final path.
    pub fn commit(self) -> io::Result<PathBuf> {
        self.tmp.as_file().sync_all()?;
        self.tmp.persist(&self.path).map_err(|e| e.error)?;
        Ok(self.path)
    }

    /// Syncs the file and renames it to the final path, or, if a file of
    /// that name exists, to the first free `name-2.ext`, `name-3.ext`, … (so
    /// that runs started in the same second keep their own logs); returns
    /// the path it took.
    pub fn commit_fresh(self) -> io::Result<PathBuf> {
        self.tmp.as_file().sync_all()?;
        let mut tmp = self.tmp;
        for n in 1..1000 {
            let candidate = if n == 1 {
                self.path.clone()
            } else {
                numbered(&self.path, n)
            };
            match tmp.persist_noclobber(&candidate) {
                Ok(_) => return Ok(candidate),
                Err(e) if e.error.kind() == io::ErrorKind::AlreadyExists => tmp = e.file,
                Err(e) => return Err(e.error),
            }
        }
        Err(io::Error::other("too many files of the same name"))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.tmp.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.tmp.flush()
    }
}

impl Seek for AtomicFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.tmp.seek(pos)
    }
}

/// Writes `bytes` to `path` atomically (see the module documentation).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)?;
    file.commit().map(|_| ())
}

/// `dir/name-N.ext` for `dir/name.ext`.
fn numbered(path: &Path, n: usize) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let name = match path.extension() {
        Some(ext) => format!("{stem}-{n}.{}", ext.to_string_lossy()),
        None => format!("{stem}-{n}"),
    };
    path.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dropped_file_leaves_nothing_and_a_committed_one_replaces() {
        let dir = tempfile::tempdir().expect("temporary folder");
        let path = dir.path().join("a.json");
        std::fs::write(&path, b"old").expect("write");
        {
            let mut f = AtomicFile::create(&path).expect("create");
            f.write_all(b"half").expect("write");
        }
        assert_eq!(std::fs::read(&path).expect("read"), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).expect("list").count(), 1);
        write_atomically(&path, b"new").expect("write");
        assert_eq!(std::fs::read(&path).expect("read"), b"new");
    }

    #[test]
    fn a_fresh_commit_never_replaces() {
        let dir = tempfile::tempdir().expect("temporary folder");
        let path = dir.path().join("run.mcap");
        std::fs::write(&path, b"first").expect("write");
        let f = AtomicFile::create(&path).expect("create");
        let took = f.commit_fresh().expect("commit");
        assert_eq!(took, dir.path().join("run-2.mcap"));
        assert_eq!(std::fs::read(&path).expect("read"), b"first");
    }
}
