//! Every shipped config under configs/ is a valid study, and the smoke study is sized for CI.

use gyromc::study::{load_study, Overrides};

#[test]
fn every_shipped_config_is_valid() {
    let mut n = 0;
    for entry in std::fs::read_dir("configs").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            // A study, or a sweep whose every cell is a valid study.
            gyromc::sweep::load(&path, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 3);
}

#[test]
fn smoke_study_is_at_least_200_runs_of_12_hours_with_course_and_speed_changes() {
    let s = load_study(
        std::path::Path::new("configs/smoke.toml"),
        &Overrides::default(),
    )
    .unwrap();
    assert!(s.runs >= 200 && s.grid.duration_s >= 12.0 * 3600.0);
    let legs = &gyromc::systems::marine_config(s.system.as_ref())
        .unwrap()
        .vessel
        .legs;
    assert!(legs
        .windows(2)
        .any(|w| w[0].course_deg.dist != w[1].course_deg.dist));
    assert!(legs
        .windows(2)
        .any(|w| w[0].speed_kn.dist != w[1].speed_kn.dist));
}

#[test]
fn tolerance_study_is_2000_runs_of_24_hours_at_60_north() {
    let s = load_study(
        std::path::Path::new("configs/tolerance_study.toml"),
        &Overrides::default(),
    )
    .unwrap();
    assert_eq!((s.runs, s.grid.duration_s), (2000, 24.0 * 3600.0));
    assert_eq!(
        gyromc::systems::marine_config(s.system.as_ref())
            .unwrap()
            .vessel
            .start_latitude_deg
            .dist
            .nominal(),
        60.0
    );
}
