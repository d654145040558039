//! Designs by reference: `[compass] design = "designs/hsc_electric.toml"` fills the study's
//! `[compass]` table with the `[compass]` table of that file (a path relative to the file
//! that names it), and the keys the study writes beside `design` override the design's.
//!
//! A sub-table the study writes (`[compass.damping_cutout]`) overrides the design's key by key;
//! a parameter table (`{ nominal = …, tol_pct = … }`, `{ dist = …, … }`) is one value and
//! replaces the design's whole. A design file may itself name a design (resolved relative to
//! it); a file that names itself through others is a cycle and an error. Only the design
//! file's `[compass]` is read: its other sections (a design is also a short study of its own)
//! are not part of the include.
//!
//! Every key the resolved table has remembers which file wrote it, so an error about a key the
//! design wrote (an unknown key, a value out of range) names the design file and its line.

use super::error::ConfigError;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// The sections that take a `design` key.
pub const DESIGN_SECTIONS: [&str; 1] = ["compass"];

/// Keys that make a table one parameter's distribution (replaced whole, never merged).
const PARAMETER_KEYS: [&str; 6] = ["dist", "nominal", "mean", "median", "value", "low"];

/// One design file a study's section was filled from, as the manifest records it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignInclude {
    /// The section it fills (`compass`).
    pub section: String,
    /// The path as written (`designs/hsc_electric.toml`).
    pub design: String,
    /// The file read: the path resolved against the including file's folder.
    pub file: PathBuf,
    /// The file's text, so that the manifest says what was simulated even after it changes.
    pub content: String,
    /// The design this one names in its turn (resolved relative to it), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub includes: Option<Box<DesignInclude>>,
}

/// Where the keys of a resolved study came from: key path → (file, its text) for every key a
/// design file wrote and the study did not override.
#[derive(Debug, Default)]
pub struct Origins {
    by_path: BTreeMap<String, usize>,
    files: Vec<(PathBuf, String)>,
}

impl Origins {
    /// The design file that wrote `key_path` (or the table holding it), if a design did.
    pub fn file_of(&self, key_path: &str) -> Option<&(PathBuf, String)> {
        let mut path = key_path;
        loop {
            if let Some(&i) = self.by_path.get(path) {
                return Some(&self.files[i]);
            }
            // Up one level: `a.b[2].c` → `a.b[2]` → `a.b` → `a`.
            let cut = path.rfind(['.', '['])?;
            path = &path[..cut];
        }
    }

    /// `err` with the design file's name and line when its key is one a design wrote.
    pub fn attribute(&self, err: ConfigError) -> ConfigError {
        match err {
            ConfigError::Invalid { file, key, reason } => match self.file_of(&key) {
                Some((design, text)) => ConfigError::Invalid {
                    file: design.clone(),
                    key,
                    reason,
                }
                .located(text),
                None => ConfigError::Invalid { file, key, reason },
            },
            other => other,
        }
    }
}

/// Replaces every `design` key of the [`DESIGN_SECTIONS`] of `table` (read from `file`) by the
/// design's keys, the section's own keys over them. Returns what was included and where each
/// included key came from.
pub fn resolve_designs(
    table: &mut Table,
    file: &Path,
) -> Result<(Vec<DesignInclude>, Origins), ConfigError> {
    let mut includes = Vec::new();
    let mut origins = Origins::default();
    for section in DESIGN_SECTIONS {
        let Some(Value::Table(t)) = table.get_mut(section) else {
            continue;
        };
        if !t.contains_key("design") {
            continue;
        }
        let mut chain = vec![canonical(file)];
        let (resolved, include) =
            resolve_section(t, section, file, None, &mut chain, &mut origins)?;
        *t = resolved;
        includes.push(include);
    }
    Ok((includes, origins))
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// `section` (a table of `file` with a `design` key) resolved: the design's table (itself
/// resolved), `section`'s keys over it. `own_text` is `file`'s text when `file` is itself a
/// design (its keys are then attributed to it), None for the study.
fn resolve_section(
    section: &Table,
    name: &str,
    file: &Path,
    own_text: Option<&str>,
    chain: &mut Vec<PathBuf>,
    origins: &mut Origins,
) -> Result<(Table, DesignInclude), ConfigError> {
    let key = format!("{name}.design");
    let invalid = |reason: String| ConfigError::Invalid {
        file: file.to_path_buf(),
        key: key.clone(),
        reason,
    };
    let design = match &section["design"] {
        Value::String(s) => s.clone(),
        other => {
            return Err(invalid(format!(
                "expected the path of a design file (a string such as \"designs/hsc_electric.toml\"), got {}",
                other.type_str()
            )))
        }
    };
    let path = file.parent().unwrap_or(Path::new("")).join(&design);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        invalid(format!(
            "cannot read the design file {}: {e} (a design's path is relative to the folder of the file that names it)",
            path.display()
        ))
    })?;
    let here = canonical(&path);
    if let Some(k) = chain.iter().position(|p| *p == here) {
        let cycle: Vec<String> = chain[k..]
            .iter()
            .chain(std::iter::once(&here))
            .map(|p| p.display().to_string())
            .collect();
        return Err(invalid(format!(
            "the design files name each other in a cycle: {}",
            cycle.join(" → ")
        )));
    }
    let root: Table = toml::from_str(&text).map_err(|e| ConfigError::Syntax {
        file: path.clone(),
        message: e.to_string(),
    })?;
    let base = match root.get(name) {
        Some(Value::Table(t)) => t.clone(),
        _ => {
            return Err(invalid(format!(
            "the design file {} has no [{name}] table: expected the [{name}] table the study takes",
            path.display()
        )))
        }
    };
    chain.push(here);
    let (mut base, nested) = if base.contains_key("design") {
        let (resolved, inner) = resolve_section(&base, name, &path, Some(&text), chain, origins)?;
        (resolved, Some(Box::new(inner)))
    } else {
        origins.files.push((path.clone(), text.clone()));
        let i = origins.files.len() - 1;
        for k in base.keys() {
            origins.by_path.insert(format!("{name}.{k}"), i);
        }
        (base, None)
    };
    chain.pop();
    let mut over = section.clone();
    over.remove("design");
    let written: Vec<String> = over.keys().cloned().collect();
    merge(&mut base, over, name, origins);
    // The keys `file` writes over its design are that file's when it is a design itself.
    if let Some(own) = own_text {
        origins.files.push((file.to_path_buf(), own.to_string()));
        let i = origins.files.len() - 1;
        for k in written {
            origins.by_path.insert(format!("{name}.{k}"), i);
        }
    }
    Ok((
        base,
        DesignInclude {
            section: name.to_string(),
            design,
            file: path,
            content: text,
            includes: nested,
        },
    ))
}

fn is_parameter(t: &Table) -> bool {
    PARAMETER_KEYS.iter().any(|k| t.contains_key(*k))
}

/// `over`'s keys into `base`: sub-tables key by key, anything else (a parameter table
/// included) replacing the base's value. The keys `over` writes are no longer a design's.
fn merge(base: &mut Table, over: Table, path: &str, origins: &mut Origins) {
    for (k, v) in over {
        let key_path = format!("{path}.{k}");
        match (base.get_mut(&k), v) {
            (Some(Value::Table(b)), Value::Table(o)) if !is_parameter(b) && !is_parameter(&o) => {
                // The sub-table keeps the design's keys the study does not write.
                if let Some(i) = origins.by_path.remove(&key_path) {
                    for bk in b.keys() {
                        origins.by_path.insert(format!("{key_path}.{bk}"), i);
                    }
                }
                merge(b, o, &key_path, origins);
            }
            (_, v) => {
                origins.by_path.retain(|p, _| {
                    !(p == &key_path
                        || p.starts_with(&format!("{key_path}."))
                        || p.starts_with(&format!("{key_path}[")))
                });
                base.insert(k, v);
            }
        }
    }
}

/// The `[name]` table the design named at `table[name].design` gives (resolved, before the
/// study's own keys), for a sweep that sets a key the design writes; None when `table` names
/// no design there or it cannot be read (the study's reading reports why).
pub fn design_table(table: &Table, name: &str, file: &Path) -> Option<Table> {
    let Some(Value::Table(t)) = table.get(name) else {
        return None;
    };
    let mut only = Table::new();
    only.insert("design".into(), t.get("design")?.clone());
    let mut chain = vec![canonical(file)];
    resolve_section(&only, name, file, None, &mut chain, &mut Origins::default())
        .ok()
        .map(|(t, _)| t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    fn tmp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("gyromc-include-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("designs")).unwrap();
        d
    }

    #[test]
    fn study_keys_override_the_designs_and_sub_tables_merge_key_by_key() {
        let d = tmp("merge");
        write(
            &d,
            "designs/a.toml",
            "[study]\nname = \"x\"\n[compass]\nvariant = \"electric\"\nk = { nominal = 1.0, tol_pct = 2.0 }\n[compass.cut]\nhold_s = 600.0\ntau_s = 5.0\n",
        );
        let study = write(
            &d,
            "s.toml",
            "[compass]\ndesign = \"designs/a.toml\"\nk = 3.0\n[compass.cut]\nhold_s = 300.0\n",
        );
        let mut t: Table = toml::from_str(&std::fs::read_to_string(&study).unwrap()).unwrap();
        let (inc, origins) = resolve_designs(&mut t, &study).unwrap();
        let c = t["compass"].as_table().unwrap();
        assert!(!c.contains_key("design"));
        assert_eq!(c["variant"].as_str(), Some("electric"));
        assert_eq!(c["k"].as_float(), Some(3.0));
        assert_eq!(c["cut"]["hold_s"].as_float(), Some(300.0));
        assert_eq!(c["cut"]["tau_s"].as_float(), Some(5.0));
        assert_eq!(inc.len(), 1);
        assert_eq!(inc[0].design, "designs/a.toml");
        assert!(inc[0].content.contains("variant = \"electric\""));
        // The design wrote variant and cut.tau_s; the study wrote k and cut.hold_s.
        assert!(origins.file_of("compass.variant").is_some());
        assert!(origins.file_of("compass.cut.tau_s").is_some());
        assert!(origins.file_of("compass.k").is_none());
        assert!(origins.file_of("compass.cut.hold_s").is_none());
    }

    #[test]
    fn a_parameter_table_replaces_the_designs_whole() {
        let d = tmp("param");
        write(
            &d,
            "designs/a.toml",
            "[compass]\nk = { nominal = 1.0, tol_pct = 2.0 }\n",
        );
        let study = write(
            &d,
            "s.toml",
            "[compass]\ndesign = \"designs/a.toml\"\nk = { dist = \"normal\", mean = 1.0, std = 0.1 }\n",
        );
        let mut t: Table = toml::from_str(&std::fs::read_to_string(&study).unwrap()).unwrap();
        resolve_designs(&mut t, &study).unwrap();
        let k = t["compass"]["k"].as_table().unwrap();
        assert!(!k.contains_key("nominal") && !k.contains_key("tol_pct"));
        assert_eq!(k["std"].as_float(), Some(0.1));
    }

    #[test]
    fn missing_files_cycles_and_designs_without_the_section_are_errors_naming_the_file() {
        let d = tmp("errors");
        let study = write(&d, "s.toml", "[compass]\ndesign = \"designs/none.toml\"\n");
        let mut t: Table = toml::from_str(&std::fs::read_to_string(&study).unwrap()).unwrap();
        let e = resolve_designs(&mut t, &study).unwrap_err().to_string();
        assert!(
            e.contains("s.toml") && e.contains("compass.design") && e.contains("none.toml"),
            "{e}"
        );

        write(&d, "designs/a.toml", "[compass]\ndesign = \"b.toml\"\n");
        write(&d, "designs/b.toml", "[compass]\ndesign = \"a.toml\"\n");
        let study = write(&d, "s2.toml", "[compass]\ndesign = \"designs/a.toml\"\n");
        let mut t: Table = toml::from_str(&std::fs::read_to_string(&study).unwrap()).unwrap();
        let e = resolve_designs(&mut t, &study).unwrap_err().to_string();
        assert!(
            e.contains("cycle") && e.contains("a.toml → ") && e.contains("b.toml"),
            "{e}"
        );

        write(&d, "designs/c.toml", "[vessel]\nx = 1\n");
        let study = write(&d, "s3.toml", "[compass]\ndesign = \"designs/c.toml\"\n");
        let mut t: Table = toml::from_str(&std::fs::read_to_string(&study).unwrap()).unwrap();
        let e = resolve_designs(&mut t, &study).unwrap_err().to_string();
        assert!(
            e.contains("c.toml") && e.contains("no [compass] table"),
            "{e}"
        );
    }

    #[test]
    fn a_design_may_name_a_design_relative_to_itself() {
        let d = tmp("nested");
        write(
            &d,
            "designs/base.toml",
            "[compass]\nvariant = \"electric\"\nh = 5.0\n",
        );
        write(
            &d,
            "designs/plus.toml",
            "[compass]\ndesign = \"base.toml\"\nh = 6.0\n",
        );
        let study = write(&d, "s.toml", "[compass]\ndesign = \"designs/plus.toml\"\n");
        let mut t: Table = toml::from_str(&std::fs::read_to_string(&study).unwrap()).unwrap();
        let (inc, origins) = resolve_designs(&mut t, &study).unwrap();
        assert_eq!(t["compass"]["h"].as_float(), Some(6.0));
        assert_eq!(t["compass"]["variant"].as_str(), Some("electric"));
        assert_eq!(inc[0].includes.as_ref().unwrap().design, "base.toml");
        let (f, _) = origins.file_of("compass.h").unwrap();
        assert!(f.ends_with("plus.toml"), "{}", f.display());
        let (f, _) = origins.file_of("compass.variant").unwrap();
        assert!(f.ends_with("base.toml"), "{}", f.display());
    }
}
