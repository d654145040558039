//! `--junit FILE`: the checks and pass probabilities a run judges as a JUnit XML report, read
//! back with Python's `xml.etree` (a parser this project did not write: the oracle for
//! well-formed, properly escaped XML) and compared with `checks.parquet` and the exit code:
//! one testcase per check, a `<failure>` exactly where a check fails its gate, its message
//! with the value, limit and interval. A sweep is judged like a study: a `[[check]]` failing
//! in its cells makes it exit 3 and fail its cells' testcases. Without `python3` the parse
//! fails under `GYROMC_REQUIRE_TOOLS=1` and otherwise prints that it skipped.

use crate::common::{gyromc, read_parquet, tmp, tool_missing};
use std::path::Path;
use std::process::Command;

/// Every testcase of a JUnit file as Python's xml.etree reads it, as JSON:
/// `{"tests": n, "failures": n, "suites": [{"name", "tests", "failures",
///   "cases": [{"classname", "name", "failure", "out"}]}]}`; None without python3.
fn parse_junit(path: &Path) -> Option<serde_json::Value> {
    const READ: &str = r#"
import json, sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == "testsuites", root.tag
suites = []
for s in root.findall("testsuite"):
    cases = []
    for c in s.findall("testcase"):
        f = c.find("failure")
        o = c.find("system-out")
        cases.append({"classname": c.get("classname"), "name": c.get("name"),
                      "failure": None if f is None else f.get("message"),
                      "out": None if o is None else o.text})
    suites.append({"name": s.get("name"), "tests": int(s.get("tests")),
                   "failures": int(s.get("failures")), "cases": cases})
print(json.dumps({"tests": int(root.get("tests")), "failures": int(root.get("failures")),
                  "suites": suites}))
"#;
    match Command::new("python3")
        .args(["-c", READ, path.to_str().unwrap()])
        .output()
    {
        Ok(o) if o.status.success() => Some(serde_json::from_slice(&o.stdout).unwrap()),
        Ok(o) => panic!(
            "{}: xml.etree cannot read it: {}",
            path.display(),
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => {
            tool_missing("JUnit parse", &format!("no python3 ({e})"));
            None
        }
    }
}

fn cases(suite: &serde_json::Value) -> &Vec<serde_json::Value> {
    suite["cases"].as_array().unwrap()
}

#[test]
fn junit_of_smoke_checks_has_one_testcase_per_check_failing_where_checks_parquet_fails() {
    let dir = tmp("junit_smoke_checks");
    let out = dir.join("out");
    let junit = dir.join("checks.xml");
    let o = gyromc(&[
        "run",
        "configs/smoke_checks.toml",
        "--runs",
        "16",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    // At 16 runs abs_tol95_95 (which needs 59) is NaN: that check fails, exit 3.
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let checks = read_parquet(&out.join("checks.parquet"));
    let name_column = checks.column("name").unwrap().str().unwrap().clone();
    let names: Vec<String> = (0..checks.height())
        .map(|i| name_column.get(i).unwrap().to_string())
        .collect();
    let gate_column = checks
        .column("gate_passed")
        .unwrap()
        .bool()
        .unwrap()
        .clone();
    let gate: Vec<bool> = (0..checks.height())
        .map(|i| gate_column.get(i).unwrap())
        .collect();
    let Some(report) = parse_junit(&junit) else {
        return;
    };
    let suites = report["suites"].as_array().unwrap();
    assert_eq!(suites.len(), 1, "one suite for a study");
    let all = cases(&suites[0]);
    let check_cases: Vec<&serde_json::Value> = all
        .iter()
        .filter(|c| c["classname"] == "smoke_checks.check")
        .collect();
    assert_eq!(check_cases.len(), names.len(), "one testcase per check");
    for ((c, name), passed) in check_cases.iter().zip(&names).zip(&gate) {
        assert_eq!(c["name"].as_str().unwrap(), name, "in checks.parquet order");
        match (passed, c["failure"].as_str()) {
            (true, None) => {}
            (false, Some(m)) => {
                assert!(m.contains("value NaN") && m.contains("limit ≤ 0.5"), "{m}");
                assert!(m.contains("95 % CI") && m.contains("n = 16"), "{m}");
            }
            (p, f) => panic!("{name}: gate_passed {p} but failure {f:?}"),
        }
    }
    let failing = gate.iter().filter(|g| !**g).count();
    assert!(failing >= 1);
    assert_eq!(report["failures"].as_u64().unwrap() as usize, failing);
    assert_eq!(suites[0]["failures"].as_u64().unwrap() as usize, failing);
    assert_eq!(report["tests"].as_u64().unwrap() as usize, all.len());
    // The failed-run allowance is a testcase too; no run failed.
    let runs = all
        .iter()
        .find(|c| c["classname"] == "smoke_checks.runs")
        .expect("runs testcase");
    assert!(runs["failure"].is_null());
    assert!(runs["out"]
        .as_str()
        .unwrap()
        .starts_with("0 of 16 runs failed"));
}

/// smoke.toml with a `[sweep]` over the pendulosity tolerance and one check whose limit is
/// `rms_limit_deg`.
fn sweep_with_check(dir: &Path, rms_limit_deg: f64) -> std::path::PathBuf {
    let base = std::fs::read_to_string("configs/smoke.toml").unwrap();
    let text = format!(
        "{base}\n[[check]]\nname = \"settled <heading> & RMS\"\nmetric = \"heading_error_rms_deg\"\nstatistic = \"mean\"\nbelow = {rms_limit_deg}\n\n[sweep]\ndesign = \"full_factorial\"\n[[sweep.variable]]\npath = \"compass.pendulosity_n_m.tol_pct\"\nlevels = [1.0, 2.0]\n"
    );
    let path = dir.join(format!("sweep_{rms_limit_deg}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn sweep_exits_3_when_a_check_fails_in_its_cells_and_0_when_every_cell_passes() {
    let dir = tmp("junit_sweep_checks");
    for (limit_deg, code) in [(100.0, 0), (0.01, 3)] {
        let config = sweep_with_check(&dir, limit_deg);
        let out = dir.join(format!("out_{limit_deg}"));
        let junit = dir.join(format!("sweep_{limit_deg}.xml"));
        let o = gyromc(&[
            "run",
            config.to_str().unwrap(),
            "--runs",
            "6",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
            "--junit",
            junit.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "limit {limit_deg}: {stderr}");
        if code == 3 {
            assert!(
                stderr.contains("2 of 2 checks violated in 2 of 2 cells"),
                "{stderr}"
            );
            let stdout = String::from_utf8_lossy(&o.stdout);
            assert!(stdout.contains("checks failing their gate:"), "{stdout}");
        }
        let Some(report) = parse_junit(&junit) else {
            return;
        };
        let suites = report["suites"].as_array().unwrap();
        assert_eq!(suites.len(), 3, "the sweep's runs, then one suite per cell");
        for cell in &suites[1..] {
            let checks: Vec<&serde_json::Value> = cases(cell)
                .iter()
                .filter(|c| c["classname"] == "smoke.check")
                .collect();
            assert_eq!(checks.len(), 1);
            // The check's name comes back unescaped: <, > and & survived the round trip.
            assert_eq!(checks[0]["name"], "settled <heading> & RMS");
            assert_eq!(checks[0]["failure"].is_null(), code == 0, "{cell}");
            assert!(cell["name"].as_str().unwrap().contains("tol_pct"), "{cell}");
        }
        assert_eq!(
            report["failures"].as_u64().unwrap(),
            if code == 3 { 2 } else { 0 }
        );
    }
}

#[test]
fn junit_with_shard_is_refused_before_running() {
    let dir = tmp("junit_shard");
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "4",
        "--shard",
        "0/2",
        "--out",
        dir.join("out").to_str().unwrap(),
        "--junit",
        dir.join("j.xml").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("--junit needs the tables"), "{stderr}");
    assert!(!dir.join("j.xml").exists() && !dir.join("out").exists());
}

#[test]
fn junit_into_a_missing_folder_or_onto_a_directory_is_refused_before_running() {
    let dir = tmp("junit_bad_path");
    let missing = dir.join("no_such_folder").join("j.xml");
    for (path, says) in [
        (missing.as_path(), "no folder"),
        (dir.as_path(), "is a directory"),
    ] {
        let o = gyromc(&[
            "run",
            "configs/smoke.toml",
            "--runs",
            "4",
            "--out",
            dir.join("out").to_str().unwrap(),
            "--junit",
            path.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(stderr.contains(says), "{stderr}");
        assert!(!dir.join("out").exists(), "nothing run");
    }
}
