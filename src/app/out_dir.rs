//! Taking the results directory before computing: it must be gyromc's own, not busy, not
//! another study's (unless `--force`), and writable — so a bad `--out` fails now, not after
//! the computation, and a second run into the same directory is refused.

use super::error::CommandError;
use crate::output;
use crate::study::Study;
use std::path::Path;

/// Takes the results directory before computing: refuses a directory that is not gyromc's
/// ([`output::owned::classify`]) before anything is written into it, then the lock (a second
/// run into the same directory is refused), the check that it does not hold another study's
/// results (unless `force`), and the removal of the old manifest and derived files with a
/// write probe — so an unwritable `--out` fails now, not after the computation.
pub fn take(
    study: &Study,
    out: &Path,
    force: bool,
    claims: &[&str],
) -> Result<output::write::DirLock, CommandError> {
    output::owned::classify(out)?;
    let lock = output::write::DirLock::acquire(out)?;
    prepare(study, out, force, claims)?;
    Ok(lock)
}

/// Refuses a directory holding another study's results (unless `force`), then removes its old
/// manifest and derived files and probes it ([`output::write::prepare_dir`]), claiming the
/// working folders `claims` the run creates. Shards call it without the directory's lock: they
/// run at once into one directory, each locking its folder.
pub fn prepare(
    study: &Study,
    out: &Path,
    force: bool,
    claims: &[&str],
) -> Result<(), CommandError> {
    output::owned::classify(out)?;
    if !force {
        refuse_other_study(study, out)?;
    }
    Ok(output::write::prepare_dir(out, claims)?)
}

/// Refuses a directory whose tables are another study's (see [`take`]).
fn refuse_other_study(study: &Study, out: &Path) -> Result<(), CommandError> {
    if let Ok(text) = std::fs::read_to_string(out.join("manifest.json")) {
        let other = serde_json::from_str::<serde_json::Value>(&text)
            .ok()
            .and_then(|m| m["study"].as_str().map(String::from));
        if let Some(other) = other.filter(|o| *o != study.name) {
            return Err(CommandError::BadInput(format!(
                "{}: holds the results of study `{other}`, not `{}`; choose another --out or pass --force to replace them",
                out.display(),
                study.name
            )));
        }
    }
    Ok(())
}
