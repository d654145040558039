//! The report as a reader sees it. Without a browser: figures stand beside the section they
//! illustrate, alt text differs from the caption, the gyro-theodolite report has the histogram
//! of its headline azimuth error, and the plots' tick labels carry no "-0" and no trailing ".0"
//! (read from the SVG twins). With Debian's headless Chromium (`apt-get install chromium`):
//! at a 1280-px window the page is no wider than the window (wide tables scroll in their own
//! box), no interval cell wraps, and a screenshot is written for a person to look at. Without
//! Chromium that part fails under `GYROMC_REQUIRE_TOOLS=1` (as `.ci/run` sets it) and is
//! otherwise skipped, the reason printed past the test harness's capture.

use crate::common::{gyromc, tmp, tool_missing};
use std::path::{Path, PathBuf};
use std::process::Command;

fn run_and_report(dir: &Path, cfg: &str, runs: &str) -> PathBuf {
    let out = dir.join(Path::new(cfg).file_stem().unwrap());
    let o = gyromc(&[
        "run",
        cfg,
        "--runs",
        runs,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        matches!(o.status.code(), Some(0 | 3)),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = gyromc(&["report", out.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// Byte offset of a line in `md` starting with `prefix`.
fn at(md: &str, prefix: &str) -> usize {
    md.find(prefix)
        .unwrap_or_else(|| panic!("no {prefix:?} in report.md"))
}

/// The text of every `<text>` element of an SVG.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..t.find("</text>")?];
            Some(body.trim().to_string())
        })
        .collect()
}

#[test]
fn figures_stand_beside_their_sections_with_alt_text_and_clean_ticks() {
    let dir = tmp("report_layout");
    let smoke = run_and_report(&dir, "configs/smoke.toml", "200");
    let md = std::fs::read_to_string(smoke.join("report.md")).unwrap();
    // No "Figures" section at the end: each figure follows its section's tables.
    assert!(!md.contains("## Figures"));
    let (pos, head, sens, conv) = (
        at(&md, "## Horizontal position error"),
        at(&md, "## Heading"),
        at(&md, "## Sensitivity ranking"),
        at(&md, "## Convergence"),
    );
    let scatter = at(&md, "![Scatter plot");
    assert!(
        pos < scatter && scatter < head,
        "scatter in the position section"
    );
    let heading_env = at(&md, "](plots/envelope_heading_error_deg.png)");
    assert!(
        head < heading_env && heading_env < sens,
        "heading envelope in the heading section"
    );
    let tornado = at(&md, "](plots/tornado_heading_error_rms_deg.png)");
    assert!(
        sens < tornado && tornado < conv,
        "tornado in the sensitivity section"
    );
    // Alt text says what the image is; the caption how to read it; never the same.
    let html = std::fs::read_to_string(smoke.join("report.html")).unwrap();
    let mut figures = 0;
    for fig in html.split("<figure>").skip(1) {
        let alt = &fig[fig.find("alt=\"").unwrap() + 5..];
        let alt = &alt[..alt.find('"').unwrap()];
        let cap = &fig[fig.find("<figcaption>").unwrap() + 12..fig.find("</figcaption>").unwrap()];
        assert!(!alt.is_empty() && !cap.contains(alt), "{alt} / {cap}");
        figures += 1;
    }
    assert!(figures >= 10, "{figures}");

    // Ticks: no "-0", no "2.0"; histogram counts are whole numbers; the envelope shows p01.
    let plots = smoke.join("plots");
    let numeric = |t: &str| !t.is_empty() && t.parse::<f64>().is_ok();
    for f in std::fs::read_dir(&plots).unwrap() {
        let p = f.unwrap().path();
        if p.extension().is_some_and(|e| e == "svg") {
            let texts = svg_texts(&std::fs::read_to_string(&p).unwrap());
            for t in texts.iter().filter(|t| numeric(t)) {
                assert!(
                    t != "-0" && !t.ends_with(".0"),
                    "{}: tick {t:?}",
                    p.display()
                );
            }
        }
    }
    let hist =
        svg_texts(&std::fs::read_to_string(plots.join("final_heading_error_deg.svg")).unwrap());
    assert!(
        hist.iter().any(|t| t == "0") && hist.iter().any(|t| t == "10" || t == "20"),
        "{hist:?}"
    );
    let env = std::fs::read_to_string(plots.join("envelope_heading_error_deg.svg")).unwrap();
    assert!(env.contains("p01 and p99"));
    let tor = std::fs::read_to_string(plots.join("tornado_heading_error_rms_deg.svg")).unwrap();
    assert!(
        tor.contains("Sensitivity of heading error rms (deg), R²"),
        "snake_case title"
    );

    // The gyro-theodolite report shows the distribution of its answer.
    let theo = run_and_report(&dir, "configs/gyrotheodolite.toml", "300");
    let md = std::fs::read_to_string(theo.join("report.md")).unwrap();
    assert!(
        md.contains("](plots/hist_azimuth_error_arcsec.png)"),
        "{md}"
    );
    assert!(theo.join("plots/hist_azimuth_error_arcsec.svg").exists());

    browser_layout(&smoke);
}

/// Headless Chromium at 1280 px: page width, wrapped interval cells, and a screenshot.
fn browser_layout(results: &Path) {
    let Some(chromium) = ["chromium", "chromium-browser"].into_iter().find(|b| {
        Command::new(b)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    }) else {
        tool_missing(
            "browser layout check",
            "no chromium on PATH (apt-get install chromium)",
        );
        return;
    };
    // A copy of the report with a probe that writes its measurements into the DOM.
    let html = std::fs::read_to_string(results.join("report.html")).unwrap();
    let probe = r#"<script>
var r = {page: document.documentElement.scrollWidth, view: window.innerWidth, wrapped: 0, cells: 0};
for (var td of document.querySelectorAll('td')) {
  if (td.textContent.startsWith('[')) {
    r.cells++;
    var range = document.createRange(); range.selectNodeContents(td);
    if (range.getClientRects().length > 1 || td.getBoundingClientRect().height > 40) r.wrapped++;
  }
}
// Tables wider than the text column (they scroll in their box), by their first header cells.
r.overflow = [];
for (var tw of document.querySelectorAll('.tw')) {
  if (tw.scrollWidth > tw.clientWidth + 1) {
    var h = tw.querySelectorAll('th');
    r.overflow.push(h[0].textContent + ' / ' + h[1].textContent);
  }
}
document.body.setAttribute('data-layout', JSON.stringify(r));
</script>"#;
    let probed = results.join("report_probe.html");
    std::fs::write(&probed, html.replace("</body>", &format!("{probe}</body>"))).unwrap();
    let flags = |profile: &str| -> Vec<String> {
        [
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([format!(
            "--user-data-dir={}",
            results.join(profile).display()
        )])
        .collect()
    };
    let url = |p: &Path| format!("file://{}", std::fs::canonicalize(p).unwrap().display());
    let o = Command::new(chromium)
        .args(flags("chromium_dom"))
        .args(["--window-size=1280,900", "--dump-dom"])
        .arg(url(&probed))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&o.stdout).to_string();
    let layout = dom
        .split("data-layout=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .map(|s| s.replace("&quot;", "\""))
        .unwrap_or_else(|| {
            panic!(
                "no layout from chromium: {}",
                String::from_utf8_lossy(&o.stderr)
            )
        });
    let v: serde_json::Value = serde_json::from_str(&layout).unwrap();
    eprintln!("chromium layout at 1280 px: {v}");
    let (page, view) = (v["page"].as_f64().unwrap(), v["view"].as_f64().unwrap());
    assert!(
        page <= view,
        "page {page} px wider than the {view}-px window"
    );
    assert!(v["cells"].as_u64().unwrap() > 20);
    assert_eq!(v["wrapped"].as_u64(), Some(0), "interval cells wrap: {v}");
    // The key statistics (two tables: centre and spread, tails) fit the text column.
    let overflow = v["overflow"].as_array().unwrap();
    assert!(
        !overflow
            .iter()
            .any(|o| o == "quantity / n" || o == "quantity / p95"),
        "key statistics wider than the column: {v}"
    );
    let shot = results.join("report_1280.png");
    let o = Command::new(chromium)
        .args(flags("chromium_shot"))
        .args(["--window-size=1280,3000", "--hide-scrollbars"])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(url(&results.join("report.html")))
        .output()
        .unwrap();
    assert!(shot.exists(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = std::fs::read(&shot).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // IHDR width: the screenshot is the 1280-px window.
    assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 1280);
    eprintln!("screenshot (look at it): {}", shot.display());
}
