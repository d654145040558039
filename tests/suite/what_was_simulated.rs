//! Every report and `gyromc check` say what was simulated: the instrument and its derived
//! figures (against their closed forms), the voyage, and for a sweep the swept variables'
//! levels rather than the first cell's distribution; a report of a study with failed runs
//! counts them by kind with their first reasons.

use crate::common::{gyromc, run_quiet, tmp};
use gyromc::earth::Earth;

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

#[test]
fn check_gives_the_schuler_period_and_flags_a_pendulosity_tuned_for_another_latitude() {
    // Oracle: K = H g/(RΩ cos φ) (Schuler tuning) and T = 2π/√(u_N(u_N + K/H)).
    let smoke = std::fs::read_to_string("configs/smoke.toml").unwrap();
    let dir = tmp("simulated_check");
    let at60 = dir.join("at60.toml");
    // The smoke compass is Schuler-tuned at 45°; at 60° its K is cos 60°/cos 45° − 1 = −29 %
    // off the tuned value.
    std::fs::write(
        &at60,
        smoke.replace("start_latitude_deg = 45.0", "start_latitude_deg = 60.0"),
    )
    .unwrap();
    let o = gyromc(&["check", "configs/smoke.toml"]);
    let out = stdout(&o);
    let e = Earth::default();
    let k45 = e.schuler_pendulosity_n_m(5.0, 45f64.to_radians());
    let u_n = e.rate_rad_s * 45f64.to_radians().cos();
    let period_min = std::f64::consts::TAU / (u_n * (u_n + 0.1493 / 5.0)).sqrt() / 60.0;
    assert!(
        out.contains(&format!("undamped period {:.2} min", period_min)),
        "{period_min}\n{out}"
    );
    assert!(
        out.contains("Schuler-tuned at 45°")
            && !out.contains("not Schuler-tuned")
            && (0.1493 / k45 - 1.0).abs() < 0.05,
        "{out}"
    );
    let o = gyromc(&["check", at60.to_str().unwrap()]);
    let out = stdout(&o);
    let off = 100.0 * (0.1493 / e.schuler_pendulosity_n_m(5.0, 60f64.to_radians()) - 1.0);
    assert!(
        out.contains(&format!("not Schuler-tuned: K is {off:+.1} % off")),
        "{off}\n{out}"
    );
    for words in [
        "leg 1: course 45°, speed 15 kn, 3 h",
        "leg 4: course 270°, speed 18 kn, 3 h",
        "sea state: calm",
        "control laws: speed-error correction on, damping cut-out off",
    ] {
        assert!(out.contains(words), "missing \"{words}\" in\n{out}");
    }
    assert_eq!(
        gyromc::app::plural(1, "sampled parameter"),
        "1 sampled parameter"
    );
    assert_eq!(
        gyromc::app::plural(3, "sampled parameter"),
        "3 sampled parameters"
    );
}

#[test]
fn a_sweep_shows_its_levels_not_the_first_cells_distribution_in_check_and_report() {
    let o = gyromc(&["check", "configs/pendulosity_damping_sweep.toml"]);
    let out = stdout(&o);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        out.contains("K = swept by cell: compass.pendulosity_n_m.tol_pct ∈ {0.5, 1, 2, 5}"),
        "{out}"
    );
    assert!(
        !out.contains("tol_pct = 0.5 }"),
        "the first cell's tolerance shown as the study's:\n{out}"
    );
    let dir = tmp("simulated_sweep");
    run_quiet(
        std::path::Path::new("configs/pendulosity_damping_sweep.toml"),
        12,
        &dir,
    );
    let o = gyromc(&["report", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let sampled = &md[md.find("### Sampled inputs").expect("sampled inputs")..];
    assert!(
        sampled.contains(
            "| `compass.pendulosity_n_m` | swept by cell: `compass.pendulosity_n_m.tol_pct` ∈ {0.5, 1, 2, 5} |"
        ),
        "{sampled}"
    );
    assert!(md.contains("### What was simulated"), "{md}");
}

#[test]
fn a_report_counts_failed_runs_by_kind_with_their_reasons_and_a_remedy() {
    // H drawn from a normal that reaches below 0: some draws are impossible.
    let smoke = std::fs::read_to_string("configs/smoke.toml").unwrap();
    let text = smoke
        .replace(
            "spin_momentum_n_m_s = 5.0",
            "spin_momentum_n_m_s = { dist = \"normal\", mean = 5.0, std = 5.0 }",
        )
        .replace("max_failed_fraction = 0.0", "max_failed_fraction = 1.0");
    assert_ne!(text, smoke);
    let dir = tmp("simulated_failures");
    let cfg = dir.join("failing.toml");
    std::fs::write(&cfg, text).unwrap();
    let out = dir.join("out");
    run_quiet(&cfg, 40, &out);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let impossible = manifest["failures_by_kind"]["impossible_draw"]
        .as_u64()
        .expect("some impossible draws");
    let o = gyromc(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let section = &md[md.find("## Failed runs").expect("a failures section")..];
    let row = section
        .lines()
        .find(|l| l.starts_with("| `impossible_draw` |"))
        .unwrap_or_else(|| panic!("{section}"));
    assert!(row.contains(&format!("| {impossible} | run ")), "{row}");
    assert!(row.contains("compass.spin_momentum_n_m_s"), "{row}");
    assert!(row.contains("truncate it"), "{row}");
}

#[test]
fn check_of_the_theodolite_and_the_navigator_lists_their_own_sections() {
    let o = gyromc(&["check", "configs/gyrotheodolite.toml"]);
    let out = stdout(&o);
    assert!(
        out.contains("    theodolite: air_damping_n_m_s_rad")
            && out.contains(
                "spin_momentum_n_m_s { nominal = 0.3, tol_pct = 1.0 } = uniform on [0.297, 0.303]"
            )
            && out.contains("    observation: "),
        "{out}"
    );
    let o = gyromc(&["check", "configs/ishlinsky.toml"]);
    let out = stdout(&o);
    assert!(
        out.contains("    instrument: marine gyrocompass, horizontal_damping")
            && out.contains("    navigator: ")
            && out.contains("directional_gyro ("),
        "{out}"
    );
}
