//! Which names in a directory gyromc can prove it wrote: the marker `.gyromc-owned` lists them
//! (each claimed before the file is created, so a killed run's files are listed too). A
//! directory is a gyromc results directory only when it holds the marker, or a manifest.json
//! written by gyromc (directories of earlier versions: then the manifest's tables are what gyromc
//! wrote). Only listed names that are gyromc's own file names are ever removed; any other
//! non-empty directory is refused, with or without `--force`.

use super::safe;
use super::write::{io_err, OutputError};
use crate::analysis::data::SPILL_FILE;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::Path;

/// The marker file in a results directory.
pub const MARKER: &str = ".gyromc-owned";
/// The lock file ([`super::write::DirLock`]): present while gyromc itself writes the directory.
pub const LOCK: &str = ".gyromc.lock";

/// The tables gyromc writes (as `<name>.parquet`, and by `report --format csv` as `<name>.csv`).
const TABLES: [&str; 16] = [
    "runs",
    "stats",
    "example_runs",
    "stats_ci",
    "position_stats",
    "heading_stats",
    "summary",
    "convergence",
    "sensitivity",
    "sobol_indices",
    "checks",
    "series",
    "cells",
    "cell_differences",
    "allocation",
    "compare",
];

/// Other files and working directories gyromc writes into a results directory.
const OTHERS: [&str; 8] = [
    "manifest.json",
    "report.md",
    "report.html",
    "compare.md",
    SPILL_FILE,
    "shards",
    "cells",
    "plots",
];

/// Whether `name` (relative to a results directory) is one gyromc writes: a name of its own
/// vocabulary, or a figure `plots/<stem>.png|svg`. A marker's other entries are ignored, so
/// even an edited marker cannot make gyromc remove a file of another program.
pub fn is_gyromc_name(name: &str) -> bool {
    if let Some(figure) = name.strip_prefix("plots/") {
        return !figure.is_empty()
            && !figure.starts_with('.')
            && !figure.contains('/')
            && (figure.ends_with(".png") || figure.ends_with(".svg"));
    }
    OTHERS.contains(&name)
        || TABLES.iter().any(|t| {
            name.strip_prefix(t)
                .is_some_and(|ext| ext == ".parquet" || ext == ".csv")
        })
}

#[derive(Debug, Serialize, Deserialize)]
struct Marker {
    tool: String,
    /// Why the file is there, for a user who finds it.
    about: String,
    files: BTreeSet<String>,
}

/// A directory gyromc may write.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DirState {
    /// Missing or empty (but for gyromc's own lock).
    New,
    /// A gyromc results directory; the names it can prove it wrote.
    Results { owned: BTreeSet<String> },
}

/// The names the marker of `dir` lists (gyromc names only); None when there is no readable
/// marker.
pub fn read_marker(dir: &Path) -> Option<BTreeSet<String>> {
    let path = dir.join(MARKER);
    if safe::entry(&path).ok()? != safe::Entry::File {
        return None;
    }
    let text = std::fs::read_to_string(path).ok()?;
    let m: Marker = serde_json::from_str(&text).ok()?;
    (m.tool == "gyromc").then(|| m.files.into_iter().filter(|n| is_gyromc_name(n)).collect())
}

/// Writes the marker of `dir` listing `files` (atomically; the temporary name carries the pid,
/// since the shards of one study prepare the directory at once).
pub fn write_marker(dir: &Path, files: &BTreeSet<String>) -> Result<(), OutputError> {
    use std::io::Write;
    let marker = Marker {
        tool: "gyromc".into(),
        about: "the files gyromc wrote in this directory; it removes only these".into(),
        files: files.clone(),
    };
    let text = serde_json::to_string_pretty(&marker).expect("marker serialises");
    let path = dir.join(MARKER);
    let tmp = dir.join(format!("{MARKER}.{}.partial", std::process::id()));
    let result = (|| {
        let mut f = safe::create_fresh(&tmp).map_err(io_err(&tmp))?;
        f.write_all(text.as_bytes()).map_err(io_err(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(io_err(&path))
    })();
    if result.is_err() {
        let _ = safe::remove_name(&tmp);
    }
    result
}

/// Adds `names` to the marker of `dir` before gyromc creates them. In a directory with a
/// marker, a name not listed there but taken (a file the user put beside the results) is
/// refused rather than overwritten.
pub fn claim<'a>(dir: &Path, names: impl IntoIterator<Item = &'a str>) -> Result<(), OutputError> {
    let marker = read_marker(dir);
    let mut files = marker.clone().unwrap_or_default();
    let mut changed = marker.is_none();
    for n in names {
        debug_assert!(is_gyromc_name(n), "{n} is not a gyromc name");
        if !is_gyromc_name(n) || files.contains(n) {
            continue;
        }
        let path = dir.join(n);
        let there = safe::entry(&path).map_err(io_err(&path))?;
        if marker.is_some() && there != safe::Entry::Missing {
            let what = match there {
                safe::Entry::Link { .. } => "is a symbolic link",
                _ => "is there",
            };
            return Err(OutputError::Refused {
                path,
                reason: format!(
                    "{what}, but gyromc did not make it (it is not listed in {MARKER}); gyromc neither overwrites nor writes through it: move it away or choose another directory"
                ),
            });
        }
        files.insert(n.to_string());
        changed = true;
    }
    if changed {
        write_marker(dir, &files)?;
    }
    Ok(())
}

/// Adds `names` of files gyromc has just written (figures, named once drawn) to the marker.
pub fn claim_written<'a>(
    dir: &Path,
    names: impl IntoIterator<Item = &'a str>,
) -> Result<(), OutputError> {
    let mut files = read_marker(dir).unwrap_or_default();
    files.extend(
        names
            .into_iter()
            .filter(|n| is_gyromc_name(n))
            .map(String::from),
    );
    write_marker(dir, &files)
}

/// What a results directory of an earlier gyromc (no marker) proves it wrote: its manifest,
/// the tables the manifest lists, and shard or cell folders holding gyromc shard manifests.
fn legacy_owned(dir: &Path) -> Option<BTreeSet<String>> {
    let gyromc_json = |p: &Path| {
        std::fs::read_to_string(p)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .filter(|v| v["tool"] == "gyromc")
    };
    let mut owned = BTreeSet::new();
    if let Some(m) = gyromc_json(&dir.join("manifest.json")) {
        owned.insert("manifest.json".to_string());
        if let Some(tables) = m["tables"].as_object() {
            owned.extend(tables.keys().filter(|n| is_gyromc_name(n)).cloned());
        }
    }
    let holds_shard = |shards: &Path| {
        std::fs::read_dir(shards).is_ok_and(|es| {
            es.flatten()
                .any(|e| gyromc_json(&e.path().join("manifest.json")).is_some())
        })
    };
    if safe::entry(&dir.join("shards")).ok() == Some(safe::Entry::Dir)
        && holds_shard(&dir.join("shards"))
    {
        owned.insert("shards".to_string());
    }
    if safe::entry(&dir.join("cells")).ok() == Some(safe::Entry::Dir)
        && holds_shard(&dir.join("cells/cell-0/shards"))
    {
        owned.insert("cells".to_string());
    }
    (!owned.is_empty()).then_some(owned)
}

/// Whether gyromc may write `dir`, and what in it is gyromc's. Refused (with what is wrong
/// and what to do): a file or a dangling link as `--out`, and a non-empty directory that is
/// not a gyromc results directory.
pub fn classify(dir: &Path) -> Result<DirState, OutputError> {
    let refused = |reason: String| OutputError::Refused {
        path: dir.to_path_buf(),
        reason,
    };
    match safe::entry(dir).map_err(io_err(dir))? {
        safe::Entry::Missing => return Ok(DirState::New),
        safe::Entry::Link { dangling: true } => {
            return Err(refused(
                "is a symbolic link to nothing (its target does not exist); create the target directory or choose another --out".into(),
            ))
        }
        safe::Entry::File => {
            return Err(refused(
                "is a file, not a directory; choose another --out (gyromc never replaces a file by a results directory)".into(),
            ))
        }
        safe::Entry::Link { dangling: false } if !dir.is_dir() => {
            return Err(refused(
                "is a symbolic link to a file, not a directory; choose another --out".into(),
            ))
        }
        _ => {}
    }
    // Listed before the marker is looked for: gyromc writes the marker before anything else
    // it puts in a directory, so whatever another run (a shard starting at the same moment)
    // added by the time of the listing, its marker is found below.
    let mut others: Vec<String> = std::fs::read_dir(dir)
        .map_err(io_err(dir))?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        // gyromc's own lock, probe and marker do not make a directory someone else's.
        .filter(|n| n != LOCK && !n.starts_with(".gyromc.probe") && !n.starts_with(MARKER))
        .collect();
    if let Some(owned) = read_marker(dir) {
        // A marker of this version, together with what an older manifest proves.
        let mut owned = owned;
        owned.extend(legacy_owned(dir).unwrap_or_default());
        return Ok(DirState::Results { owned });
    }
    if let Some(owned) = legacy_owned(dir) {
        return Ok(DirState::Results { owned });
    }
    if others.is_empty() {
        return Ok(DirState::New);
    }
    others.sort();
    let shown: Vec<String> = others.iter().take(3).map(|n| format!("`{n}`")).collect();
    Err(refused(format!(
        "is not empty ({}{}) and is not a gyromc results directory (no {MARKER} or gyromc manifest.json); gyromc writes only into a new or empty directory or one it wrote, so that it never removes files it did not write (--force does not change this): choose another --out, e.g. {}",
        shown.join(", "),
        if others.len() > 3 {
            format!(" and {} more", others.len() - 3)
        } else {
            String::new()
        },
        dir.join("results").display()
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--out /` deleted `/plots` and `/report.md`: the root is refused, read-only.
    #[test]
    fn the_root_directory_is_not_a_results_directory() {
        let e = classify(Path::new("/")).unwrap_err();
        assert!(matches!(e, OutputError::Refused { .. }), "{e}");
        assert!(
            e.to_string().contains("not a gyromc results directory"),
            "{e}"
        );
    }

    /// A results directory of an earlier gyromc (a manifest, no marker) is still gyromc's,
    /// and only its manifest and the tables it lists are.
    #[test]
    fn an_earlier_versions_results_directory_owns_its_manifest_and_tables() {
        let d = std::env::temp_dir().join(format!("gyromc-owned-legacy-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(
            d.join("manifest.json"),
            r#"{"tool": "gyromc", "tables": {"runs.parquet": {}, "../evil": {}}}"#,
        )
        .unwrap();
        std::fs::write(d.join("notes.md"), "mine").unwrap();
        let owned: BTreeSet<String> = ["manifest.json", "runs.parquet"].map(String::from).into();
        assert_eq!(classify(&d).unwrap(), DirState::Results { owned });
        // A manifest of another tool does not make it gyromc's.
        std::fs::write(d.join("manifest.json"), r#"{"tool": "other"}"#).unwrap();
        assert!(classify(&d).is_err());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn only_gyromc_file_names_count_as_owned() {
        for ok in [
            "runs.parquet",
            "runs.csv",
            "manifest.json",
            "plots",
            "plots/envelope.png",
            "plots/x.svg",
            "shards",
            SPILL_FILE,
        ] {
            assert!(is_gyromc_name(ok), "{ok}");
        }
        for bad in [
            "notes.md",
            "../x.parquet",
            "plots/../../etc",
            "plots/a/b.png",
            "plots/.x.png",
            "runs.parquet.bak",
            "/etc/passwd",
            "",
            "plots/",
        ] {
            assert!(!is_gyromc_name(bad), "{bad}");
        }
    }
}
