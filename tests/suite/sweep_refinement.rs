//! Allocation to a resolution (`[sweep.specification] resolution`) on the shipped
//! pendulosity × damping sweep: a level read between the grid's repeats the grid cell's runs
//! exactly (common random numbers), runs beyond the grid's equal a fresh study of more runs,
//! what cannot be made exact is refused, and a run writes the refined allocation with every
//! confirmation on runs the search never used. The statement's coverage is simulated in the
//! procedure's unit tests (`sweep::refine`).

use crate::common::{gyromc, read_parquet, tmp};
use gyromc::study::Overrides;
use gyromc::sweep::refine_runs::level_passes;
use gyromc::sweep::{load, Loaded, Sweep};
use polars::prelude::*;
use std::path::{Path, PathBuf};

const SHIPPED: &str = "configs/pendulosity_damping_sweep.toml";

fn sweep_of(path: &Path, runs: usize) -> Sweep {
    let o = Overrides {
        runs: Some(runs),
        seed: None,
    };
    match load(path, &o).unwrap_or_else(|e| panic!("{e}")) {
        Loaded::Sweep(d) => d,
        Loaded::Study(_) => panic!("not a sweep"),
    }
}

/// The shipped sweep with `extra` appended to its `[sweep.specification]` (the last section).
fn with_specification(name: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(SHIPPED).unwrap();
    let dir = tmp(name);
    let path = dir.join("sweep.toml");
    // The design files are relative to the study file: none here, so the copy reads alike.
    std::fs::write(&path, format!("{text}\n{extra}\n")).unwrap();
    path
}

#[test]
fn level_between_grid_levels_repeats_the_grid_cells_runs_and_more_runs_equal_a_fresh_study() {
    let d = sweep_of(Path::new(SHIPPED), 60);
    let specs = d.specifications.clone();
    // Cell 1: pendulosity 0.5 %, damping 10 %. Read again as a refinement reads a level.
    let like = &d.cells[1];
    let again = d.study_at(&like.values, like).unwrap();
    let refined = level_passes(&again, &specs, 0..120, 1).unwrap();
    let grid = level_passes(&d.studies[1], &specs, 0..60, 2).unwrap();
    assert_eq!(&refined[..60], &grid[..], "runs 0..60: the grid cell's");
    // Runs 60..120 of the same streams equal those of a fresh sweep of 120 runs per cell.
    let fresh = sweep_of(Path::new(SHIPPED), 120);
    let fresh_flags = level_passes(&fresh.studies[1], &specs, 0..120, 2).unwrap();
    assert_eq!(refined, fresh_flags);
    // Not vacuous: the damping level changes the verdict of some run (at 20 % ~15 % fail).
    let mut wide = like.values.clone();
    wide[1] = 20.0;
    let at20 = level_passes(&d.study_at(&wide, like).unwrap(), &specs, 0..120, 1).unwrap();
    assert_ne!(at20, refined);
    // And a run that passes at 20 % passes at 10 % (common random numbers: the same draw,
    // scaled by the tolerance).
    assert!(at20.iter().zip(&refined).all(|(w, n)| !*w || *n));
}

#[test]
fn refinement_that_cannot_be_made_exact_or_is_misgiven_is_a_config_error_naming_its_key() {
    let cases = [
        (
            "resolution = 0.25\n[sampling]\nmethod = \"latin_hypercube\"",
            "sweep.specification.resolution",
            "monte_carlo",
        ),
        (
            "resolution = 0.25\nrun_budget = 100",
            "sweep.specification.run_budget",
            "at least the grid's 12000 runs",
        ),
        (
            "run_budget = 100000",
            "sweep.specification.run_budget",
            "give `resolution` too",
        ),
        (
            "resolution = -1.0",
            "sweep.specification.resolution",
            "expected a width > 0",
        ),
        (
            "resolution = 0.25\nconfirmation_runs = 0",
            "sweep.specification.confirmation_runs",
            "≥ 1",
        ),
    ];
    for (k, (extra, key, reason)) in cases.iter().enumerate() {
        let path = with_specification(&format!("refine_error_{k}"), extra);
        let e = match load(&path, &Overrides::default()) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{extra}: accepted"),
        };
        assert!(
            e.contains(key) && e.contains(reason) && e.contains("sweep.toml"),
            "{extra}: {e}"
        );
    }
}

fn col_f64(df: &DataFrame, name: &str) -> Vec<f64> {
    df.column(name)
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect()
}

fn col_u64(df: &DataFrame, name: &str) -> Vec<u64> {
    df.column(name)
        .unwrap()
        .u64()
        .unwrap()
        .iter()
        .map(|v| v.unwrap())
        .collect()
}

fn col_str(df: &DataFrame, name: &str) -> Vec<String> {
    df.column(name)
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|v| v.unwrap_or_default().to_string())
        .collect()
}

#[test]
fn refined_run_brackets_within_the_resolution_on_fresh_confirmation_runs_for_any_thread_count() {
    let path = with_specification("refine_run", "resolution = 1.0");
    let (mut tables, mut outs) = (Vec::new(), Vec::new());
    for threads in ["1", "2"] {
        let out = tmp(&format!("refine_run_out_{threads}"));
        outs.push(out.clone());
        let o = gyromc(&[
            "run",
            path.to_str().unwrap(),
            "--runs",
            "100",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(
            stdout.contains("refined allocation (resolution 1"),
            "{stdout}"
        );
        let refined = read_parquet(&out.join("allocation_refined.parquet"));
        let looks = read_parquet(&out.join("refinement_looks.parquet"));
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap())
                .unwrap();
        tables.push((refined, looks, manifest));
    }
    let (refined, looks, manifest) = &tables[0];
    assert!(
        refined.equals_missing(&tables[1].0),
        "threads change the refinement"
    );
    assert!(looks.equals_missing(&tables[1].1));
    // Budget: ten times the grid's 12 × 100 runs, the grid's included.
    let spent: u64 = col_u64(refined, "runs_search").iter().sum::<u64>()
        + col_u64(refined, "runs_confirmation").iter().sum::<u64>();
    assert!(spent + 1200 <= 12_000, "{spent}");
    assert_eq!(manifest["sweep"]["refinement_runs"].as_u64(), Some(spent));
    let status = col_str(refined, "status");
    let (lo, hi) = (
        col_f64(refined, "bracket_lo"),
        col_f64(refined, "bracket_hi"),
    );
    let variable = col_str(refined, "variable");
    let fixed = col_str(refined, "fixed");
    let damping = "compass.vertical_damping_n_m.tol_pct";
    // Every damping line (one per pendulosity level) straddles the requirement.
    let damping_rows: Vec<usize> = (0..status.len())
        .filter(|i| variable[*i] == damping)
        .collect();
    assert_eq!(damping_rows.len(), 4);
    for &i in &damping_rows {
        assert_ne!(status[i], "all_levels_meet");
        if status[i] == "refined" {
            assert!(
                (hi[i] - lo[i] - 1.0).abs() < 1e-9,
                "row {i}: {} … {}",
                lo[i],
                hi[i]
            );
        }
    }
    assert!(
        damping_rows.iter().any(|i| status[*i] == "refined"),
        "{status:?}"
    );
    // Each line's confirmation looks: all on the same runs, past every search look's runs,
    // the claimed level's bound ≥ 0.95 and the failed level's below.
    let (lv, lf) = (col_str(looks, "variable"), col_str(looks, "fixed"));
    let stage = col_str(looks, "stage");
    let (first, runs) = (col_u64(looks, "first_run"), col_u64(looks, "runs"));
    let level = col_f64(looks, "level");
    let lower = col_f64(looks, "lower_one_sided_95");
    for &i in &damping_rows {
        let mine: Vec<usize> = (0..lv.len())
            .filter(|k| lv[*k] == variable[i] && lf[*k] == fixed[i])
            .collect();
        let search_end = mine
            .iter()
            .filter(|k| stage[**k] != "confirmation")
            .map(|k| first[*k] + runs[*k])
            .max()
            .unwrap();
        let conf: Vec<usize> = mine
            .iter()
            .copied()
            .filter(|k| stage[*k] == "confirmation")
            .collect();
        assert!(conf.iter().all(|k| first[*k] == search_end), "line {i}");
        for k in &conf {
            if level[*k] == lo[i] {
                assert!(lower[*k] >= 0.95, "{}", lower[*k]);
            }
            if level[*k] == hi[i] {
                assert!(lower[*k] < 0.95, "{}", lower[*k]);
            }
        }
    }
    // The frontier: every row feasible by its own bound, no row dominated by another (at
    // least as large in both variables), and every confirmed damping level on it or
    // dominated by a row of it.
    let f = read_parquet(&outs[0].join("frontier.parquet"));
    let (fp, fd) = (
        col_f64(&f, "compass.pendulosity_n_m.tol_pct"),
        col_f64(&f, damping),
    );
    assert!(!fp.is_empty());
    assert!(col_f64(&f, "lower_95").iter().all(|l| *l >= 0.95));
    for a in 0..fp.len() {
        for b in 0..fp.len() {
            assert!(
                a == b || !(fp[b] >= fp[a] && fd[b] >= fd[a]),
                "row {a} dominated by row {b}"
            );
        }
    }
    for &i in &damping_rows {
        if lo[i].is_finite() {
            let p: f64 = fixed[i].rsplit("= ").next().unwrap().parse().unwrap();
            assert!(
                (0..fp.len()).any(|k| fp[k] >= p && fd[k] >= lo[i]),
                "line {}: {} not on the frontier",
                fixed[i],
                lo[i]
            );
        }
    }
}

#[test]
fn sweep_without_a_resolution_writes_no_refinement_tables() {
    let out = tmp("refine_none");
    let o = gyromc(&[
        "run",
        SHIPPED,
        "--runs",
        "20",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("allocation.parquet").exists());
    assert!(!out.join("allocation_refined.parquet").exists());
    assert!(!out.join("refinement_looks.parquet").exists());
}
