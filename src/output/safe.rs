//! Filesystem steps that never follow a link planted in a results directory: new files are
//! created with `create_new` (O_CREAT|O_EXCL, which fails on any existing name, a symbolic link
//! included, and so never writes through one), working directories under `--out` must be real
//! directories, and removals unlink names without following them.

use std::fs::File;
use std::io;
use std::path::Path;

/// Creates `path` as a new, empty file for writing. A name already there (a temporary file
/// left by a killed run, or a link planted to a victim) is unlinked first — the link itself,
/// never its target — and the creation retried once; a second clash is an error.
pub fn create_fresh(path: &Path) -> io::Result<File> {
    create_fresh_with(path, false)
}

/// [`create_fresh`], opened for reading too (a spill file is read back).
pub fn create_fresh_rw(path: &Path) -> io::Result<File> {
    create_fresh_with(path, true)
}

fn create_fresh_with(path: &Path, read: bool) -> io::Result<File> {
    let open = || {
        File::options()
            .read(read)
            .write(true)
            .create_new(true)
            .open(path)
    };
    match open() {
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
            remove_name(path)?;
            open()
        }
        other => other,
    }
}

/// Removes the name `path` if it is there: a file or a symbolic link (the link, not what it
/// points to). A directory under that name is left alone and is an error.
pub fn remove_name(path: &Path) -> io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
        Ok(m) if m.is_dir() => Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            "a directory where gyromc expected one of its files",
        )),
        Ok(_) => match std::fs::remove_file(path) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
            other => other,
        },
    }
}

/// What is at a path, without following a final symbolic link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entry {
    Missing,
    Dir,
    File,
    /// A symbolic link; `dangling` when its target does not exist.
    Link {
        dangling: bool,
    },
}

pub fn entry(path: &Path) -> io::Result<Entry> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(Entry::Missing),
        Err(e) => Err(e),
        Ok(m) if m.file_type().is_symlink() => Ok(Entry::Link {
            dangling: std::fs::metadata(path).is_err(),
        }),
        Ok(m) if m.is_dir() => Ok(Entry::Dir),
        Ok(_) => Ok(Entry::File),
    }
}

/// Why a working directory cannot be used.
fn refuse(path: &Path, what: &str) -> io::Error {
    io::Error::new(
        io::ErrorKind::AlreadyExists,
        format!(
            "{}: {what}; gyromc writes its working directories under --out itself and never through a link (remove it, or choose another --out)",
            path.display()
        ),
    )
}

/// Makes sure `path` is a real directory (created when missing; its parent must exist): a
/// symbolic link or a file there is refused, so nothing is written or removed through it.
pub fn real_dir(path: &Path) -> io::Result<()> {
    match entry(path)? {
        Entry::Dir => Ok(()),
        Entry::Missing => match std::fs::create_dir(path) {
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => real_dir_exists(path),
            other => other,
        },
        Entry::Link { .. } => Err(refuse(path, "is a symbolic link")),
        Entry::File => Err(refuse(path, "is a file, not a directory")),
    }
}

/// A directory created meanwhile by another process (shards run at once): still checked.
fn real_dir_exists(path: &Path) -> io::Result<()> {
    match entry(path)? {
        Entry::Dir => Ok(()),
        Entry::Link { .. } => Err(refuse(path, "is a symbolic link")),
        _ => Err(refuse(path, "is not a directory")),
    }
}

/// [`real_dir`] for `root/a`, `root/a/b`, … — every component below `root` (which may itself
/// be a link: the user chose it as `--out`).
pub fn real_dirs_under(root: &Path, components: &[&str]) -> io::Result<std::path::PathBuf> {
    let mut at = root.to_path_buf();
    for c in components {
        at.push(c);
        real_dir(&at)?;
    }
    Ok(at)
}

/// Removes an empty directory (not a link); a directory that still holds something — files
/// gyromc did not write — is left where it is.
pub fn remove_dir_if_empty(path: &Path) {
    if entry(path).ok() == Some(Entry::Dir) {
        let _ = std::fs::remove_dir(path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("gyromc-safe-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[cfg(unix)]
    #[test]
    fn create_fresh_replaces_a_planted_link_and_leaves_its_victim_alone() {
        use std::io::Write;
        let d = tmp("link");
        let victim = d.join("victim");
        std::fs::write(&victim, b"precious").unwrap();
        let tmpfile = d.join(".stats.parquet.partial");
        std::os::unix::fs::symlink(&victim, &tmpfile).unwrap();
        let mut f = create_fresh(&tmpfile).unwrap();
        f.write_all(b"new").unwrap();
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        assert_eq!(entry(&tmpfile).unwrap(), Entry::File);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn real_dir_refuses_a_symlinked_working_directory() {
        let d = tmp("dir");
        let elsewhere = d.join("elsewhere");
        std::fs::create_dir(&elsewhere).unwrap();
        std::os::unix::fs::symlink(&elsewhere, d.join("shards")).unwrap();
        let e = real_dirs_under(&d, &["shards", "shard-0-of-1"]).unwrap_err();
        assert!(e.to_string().contains("symbolic link"), "{e}");
        assert!(!elsewhere.join("shard-0-of-1").exists());
        real_dirs_under(&d, &["cells", "cell-0"]).unwrap();
        assert_eq!(entry(&d.join("cells/cell-0")).unwrap(), Entry::Dir);
        let _ = std::fs::remove_dir_all(&d);
    }
}
