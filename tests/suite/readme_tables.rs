//! The "Reading the tables from Python" examples of docs/tables.md (the README links to them),
//! run for real: the two Python blocks (polars, DuckDB) are taken from the file and run with
//! `python3` in a directory holding `results/smoke_checks` (all nine tables). The blocks
//! assert what they read (every table present and non-empty, the config hash in the metadata
//! equal to the manifest's), so a document that no longer matches the tables fails here.
//! Without `python3` or its polars/duckdb/pyarrow packages the test fails under
//! `GYROMC_REQUIRE_TOOLS=1` and otherwise prints that it skipped.

use crate::common::{gyromc, tmp, tool_missing};
use std::process::Command;

fn python_blocks(readme: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = readme;
    while let Some(i) = rest.find("```python\n") {
        let body = &rest[i + "```python\n".len()..];
        let end = body.find("```").expect("closed block");
        let block = &body[..end];
        for tag in ["# polars:", "# DuckDB:"] {
            if block.starts_with(tag) {
                out.push((tag.to_string(), block.to_string()));
            }
        }
        rest = &body[end + 3..];
    }
    out
}

#[test]
fn readme_polars_and_duckdb_examples_query_every_table_including_dotted_columns() {
    let readme = std::fs::read_to_string("docs/tables.md").unwrap();
    let blocks = python_blocks(&readme);
    assert_eq!(blocks.len(), 2, "docs/tables.md's polars and DuckDB blocks");
    assert!(
        blocks[1].1.contains("\"compass.pendulosity_n_m\""),
        "SQL quotes dotted names"
    );
    let probe = Command::new("python3")
        .args(["-c", "import polars, duckdb, pyarrow"])
        .output();
    match probe {
        Ok(o) if o.status.success() => {}
        Ok(o) => {
            tool_missing(
                "readme tables",
                &format!(
                    "python3 lacks polars/duckdb/pyarrow ({})",
                    String::from_utf8_lossy(&o.stderr)
                        .lines()
                        .last()
                        .unwrap_or("")
                ),
            );
            return;
        }
        Err(e) => {
            tool_missing("readme tables", &format!("no python3 ({e})"));
            return;
        }
    }
    let dir = tmp("readme_tables");
    let results = dir.join("results/smoke_checks");
    let o = gyromc(&[
        "run",
        "configs/smoke_checks.toml",
        "--out",
        results.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for (tag, code) in &blocks {
        let file = dir.join(if tag.contains("polars") {
            "readme_polars.py"
        } else {
            "readme_duckdb.py"
        });
        std::fs::write(&file, code).unwrap();
        let o = Command::new("python3")
            .arg(&file)
            .current_dir(&dir)
            .output()
            .unwrap();
        let (stdout, stderr) = (
            String::from_utf8_lossy(&o.stdout).to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        );
        assert!(
            o.status.success(),
            "{tag} block failed:\n{stdout}\n{stderr}"
        );
        // Both print the dotted column and the study's provenance.
        assert!(
            stdout.contains("compass.pendulosity_n_m") || stdout.contains("k_n_m"),
            "{stdout}"
        );
        assert!(stdout.contains("fnv1a64:"), "{tag}: {stdout}");
    }
}
