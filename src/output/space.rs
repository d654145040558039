//! Free disk space under a results directory, checked before a run or a merge computes
//! anything: a study whose scratch does not fit is refused at once (naming what it needs, what
//! is free and what reduces the need) instead of failing on a full disk hours in.

use std::io;
use std::path::Path;

/// `GYROMC_NO_DISK_CHECK=1`: skip the check, for a filesystem that takes more than it reports
/// free (one that compresses or deduplicates, a quota that is not the limit).
pub const SKIP_ENV: &str = "GYROMC_NO_DISK_CHECK";
/// `GYROMC_TEST_FREE_DISK_BYTES`: the free bytes to assume instead of asking the filesystem,
/// so that tests make the check refuse without filling a disk.
pub const FREE_BYTES_ENV: &str = "GYROMC_TEST_FREE_DISK_BYTES";

/// Bytes an unprivileged writer may still put on the filesystem holding `dir` (or, when `dir`
/// does not exist yet, its nearest existing ancestor): statvfs(3)'s `f_bavail × f_frsize`.
pub fn free_bytes(dir: &Path) -> io::Result<u64> {
    use std::os::unix::ffi::OsStrExt;
    let mut at = dir;
    while !at.exists() {
        match at.parent() {
            Some(p) if !p.as_os_str().is_empty() => at = p,
            _ => {
                at = Path::new(".");
                break;
            }
        }
    }
    let c_path = std::ffi::CString::new(at.as_os_str().as_bytes())
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
    let mut st = std::mem::MaybeUninit::<libc::statvfs>::uninit();
    // SAFETY: `c_path` is NUL-terminated and `st` is writable for one `statvfs`, which the
    // call fills in when it returns 0.
    let rc = unsafe { libc::statvfs(c_path.as_ptr(), st.as_mut_ptr()) };
    if rc != 0 {
        return Err(io::Error::last_os_error());
    }
    // SAFETY: statvfs returned 0, so it wrote the whole struct.
    let st = unsafe { st.assume_init() };
    #[allow(clippy::unnecessary_cast)] // the fields' widths differ between platforms
    Ok((st.f_bavail as u64).saturating_mul(st.f_frsize as u64))
}

/// Bytes of the regular files under `dir` (links not followed; 0 when it does not exist):
/// what a resumed run already has of its scratch.
pub fn bytes_under(dir: &Path) -> u64 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .map(|e| match e.file_type() {
            Ok(t) if t.is_dir() => bytes_under(&e.path()),
            Ok(t) if t.is_file() => e.metadata().map_or(0, |m| m.len()),
            _ => 0,
        })
        .sum()
}

/// Whether the check is switched off ([`SKIP_ENV`] set to anything but empty or `0`).
fn skipped() -> bool {
    std::env::var(SKIP_ENV).is_ok_and(|v| !v.trim().is_empty() && v.trim() != "0")
}

/// The free bytes under `dir`: [`FREE_BYTES_ENV`] when set to a number, else the
/// filesystem's figure (None when it cannot be asked: the check then lets the run start).
fn free_under(dir: &Path) -> Option<f64> {
    match std::env::var(FREE_BYTES_ENV) {
        Ok(v) => v.trim().parse::<f64>().ok(),
        Err(_) => free_bytes(dir).ok().map(|b| b as f64),
    }
}

/// Refuses (the message) when the filesystem under `dir` has fewer free bytes than
/// `need_bytes`; `doing` says what needs them ("`gyromc run` of 20000 runs") and `reduce` what
/// the user can do to need less.
pub fn check_free(dir: &Path, need_bytes: f64, doing: &str, reduce: &str) -> Result<(), String> {
    if skipped() {
        return Ok(());
    }
    match free_under(dir) {
        Some(free) if need_bytes > free => Err(format!(
            "{}: {doing} needs about {} of disk under --out while it runs, but its filesystem has {} free; {reduce}; or set {SKIP_ENV}=1 to start anyway",
            dir.display(),
            human(need_bytes),
            human(free)
        )),
        _ => Ok(()),
    }
}

/// Bytes as MB or GB with 3 significant figures.
fn human(bytes: f64) -> String {
    if bytes >= 1e9 {
        format!("{:.3} GB ({bytes:.0} bytes)", bytes / 1e9)
    } else {
        format!("{:.3} MB ({bytes:.0} bytes)", bytes / 1e6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The real statvfs path against df(1)'s figure for the same directory (coreutils, also
    /// statvfs underneath but another program's reading of it): within 1 GB, as other
    /// processes write meanwhile.
    #[test]
    fn statvfs_free_figure_agrees_with_df() {
        let dir = std::env::temp_dir();
        let free = free_bytes(&dir).unwrap();
        let df = std::process::Command::new("df")
            .args(["--output=avail", "-B1"])
            .arg(&dir)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&df.stdout).into_owned();
        let df_free: u64 = text.lines().nth(1).unwrap().trim().parse().unwrap();
        assert!(
            free > 0 && free.abs_diff(df_free) < 1 << 30,
            "{free} vs df {df_free}"
        );
        // A path not created yet is judged by its nearest existing ancestor.
        let of_missing = free_bytes(&dir.join("gyromc-space-test-missing/a/b")).unwrap();
        assert!(
            of_missing.abs_diff(free) < 1 << 30,
            "{free} vs {of_missing}"
        );
    }

    #[test]
    fn bytes_under_sums_the_files_of_a_tree() {
        let dir = std::env::temp_dir().join(format!("gyromc-space-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("a"), [0u8; 1000]).unwrap();
        std::fs::write(dir.join("sub/b"), [0u8; 234]).unwrap();
        assert_eq!(bytes_under(&dir), 1234);
        assert_eq!(bytes_under(&dir.join("none")), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
