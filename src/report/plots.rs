//! The report's figures with plotters, each as PNG and SVG: error envelope over time,
//! histogram and empirical CDF of final errors, position-error scatter with the CEP and R95
//! circles and the 95 % error ellipse, and tornado charts of the sensitivities.
//!
//! Text is drawn with DejaVu Sans, bundled in `assets/` and registered at first use, so no
//! system font library is needed.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::error::Error;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";
const SIZE: (u32, u32) = (1000, 600);
const BAND: RGBColor = RGBColor(66, 133, 244);
const MEAN: RGBColor = RGBColor(200, 40, 40);
const MEDIAN: RGBColor = RGBColor(20, 20, 20);
const P99: RGBColor = RGBColor(120, 120, 120);
/// A limit a quantity is judged against.
const LIMIT: RGBColor = RGBColor(230, 120, 0);

type PlotResult = Result<(), Box<dyn Error>>;

fn register_font() {
    static DONE: OnceLock<()> = OnceLock::new();
    DONE.get_or_init(|| {
        // The bundled file is a valid TrueType font; failing here is a build defect.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

fn text(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().into()
}

fn finish(png_tmp: &Path, png: &Path, svg: &Path, svg_text: &str) -> Result<(), String> {
    std::fs::rename(png_tmp, png).map_err(|e| format!("{}: {e}", png.display()))?;
    crate::output::write::write_text(svg, svg_text).map_err(|e| e.to_string())
}

/// Runs a chart function on both backends.
macro_rules! both {
    ($dir:expr, $stem:expr, $size:expr, $f:expr) => {{
        register_font();
        let png = $dir.join(format!("{}.png", $stem));
        let svg = $dir.join(format!("{}.svg", $stem));
        // The bitmap backend picks the format by the extension: `.png` last.
        let tmp: PathBuf = $dir.join(format!(".{}.partial.png", $stem));
        let r: Result<(), String> = (|| {
            // Made here as a new file (a link planted under the name is replaced, never
            // followed), then filled by the bitmap backend.
            crate::output::safe::create_fresh(&tmp)
                .map_err(|e| format!("{}: {e}", tmp.display()))?;
            {
                let root = BitMapBackend::new(&tmp, $size).into_drawing_area();
                $f(&root).map_err(|e| format!("{}: {e}", png.display()))?;
                root.present()
                    .map_err(|e| format!("{}: {e}", png.display()))?;
            }
            let mut s = String::new();
            {
                let root = SVGBackend::with_string(&mut s, $size).into_drawing_area();
                $f(&root).map_err(|e| format!("{}: {e}", svg.display()))?;
                root.present()
                    .map_err(|e| format!("{}: {e}", svg.display()))?;
            }
            finish(&tmp, &png, &svg, &s)
        })();
        if r.is_err() {
            let _ = crate::output::safe::remove_name(&tmp);
        }
        r.map(|_| (format!("{}.png", $stem), format!("{}.svg", $stem)))
    }};
}

fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - pad, hi + pad)
}

/// Per-time statistics of one metric for the envelope plot, and what is drawn over them.
pub struct Envelope<'a> {
    pub t_h: &'a [f64],
    pub mean: &'a [f64],
    pub p01: &'a [f64],
    pub p05: &'a [f64],
    pub p50: &'a [f64],
    pub p95: &'a [f64],
    pub p99: &'a [f64],
    /// A few individual runs, each (run number, points (t_h, value)), drawn as thin lines.
    pub runs: &'a [(u32, Vec<(f64, f64)>)],
    /// Times (h) at which the voyage changes leg: dotted vertical lines.
    pub leg_changes_h: &'a [f64],
    /// Limits that apply over time, each (from t_h, values): horizontal lines from then on.
    pub limits: &'a [(f64, Vec<f64>)],
}

/// Width of the envelope's chart; its legend takes the strip to the right.
const ENVELOPE_CHART: u32 = 1000;
/// The strip beside a chart that holds its legend (never over the data).
const KEY_STRIP: u32 = 330;
/// Colour of the individual runs' lines.
const RUN: RGBColor = RGBColor(110, 60, 160);
/// Colour of the leg-change markers.
const LEG: RGBColor = RGBColor(60, 140, 60);

/// One entry of a legend drawn beside a chart: a filled box, a line or a dashed line.
enum Key {
    Fill(RGBAColor),
    Line(ShapeStyle),
    Dashed(ShapeStyle),
}

/// Draws `entries` as a legend on `key` (a strip beside the chart), from the top.
fn draw_key<DB: DrawingBackend>(
    key: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[(Key, String)],
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    for (i, (k, label)) in entries.iter().enumerate() {
        let y = 70 + 30 * i as i32;
        match k {
            Key::Fill(c) => key.draw(&Rectangle::new([(8, y - 7), (36, y + 7)], c.filled()))?,
            Key::Line(st) => key.draw(&PathElement::new(vec![(8, y), (36, y)], *st))?,
            Key::Dashed(st) => {
                key.draw(&PathElement::new(vec![(8, y), (17, y)], *st))?;
                key.draw(&PathElement::new(vec![(25, y), (36, y)], *st))?;
            }
        }
        key.draw(&Text::new(label.clone(), (46, y - 9), text(16)))?;
    }
    Ok(())
}

fn line<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    pts: Vec<(f64, f64)>,
    style: ShapeStyle,
    label: &str,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    chart
        .draw_series(LineSeries::new(pts, style))?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
    Ok(())
}

/// Axis tick labels: "2", not "2.0"; never "-0".
fn tick(v: &f64) -> String {
    super::doc::tick(*v)
}

fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    pos: SeriesLabelPosition,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(text(17))
        .draw()?;
    Ok(())
}

fn envelope_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    y_desc: &str,
    e: &Envelope,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    // The chart on the left, its legend in a strip beside it: no legend over the curves.
    let (root, key) = root.split_horizontally(ENVELOPE_CHART);
    let limit_values = e.limits.iter().flat_map(|(_, v)| v.iter().copied());
    let run_values = e.runs.iter().flat_map(|(_, p)| p.iter().map(|q| q.1));
    let (y0, y1) = span(
        e.p01
            .iter()
            .chain(e.p99)
            .chain(e.mean)
            .copied()
            .chain(run_values)
            .chain(limit_values),
    );
    let (x0, x1) = (
        e.t_h.first().copied().unwrap_or(0.0),
        e.t_h.last().copied().unwrap_or(1.0).max(1e-9),
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, text(24))
        .margin(16)
        // Room for the last x tick's label, centred on the right edge.
        .margin_right(40)
        .x_label_area_size(56)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("time since start (h)")
        .y_desc(y_desc)
        .label_style(text(17))
        .axis_desc_style(text(19))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    let mut keys: Vec<(Key, String)> = Vec::new();
    let legs: Vec<f64> = e
        .leg_changes_h
        .iter()
        .copied()
        .filter(|t| *t > x0 && *t < x1)
        .collect();
    // Leg changes first, under everything else: dotted verticals at each change.
    for t in &legs {
        chart.draw_series(DashedLineSeries::new(
            vec![(*t, y0), (*t, y1)],
            3,
            5,
            LEG.stroke_width(2),
        ))?;
    }
    if !legs.is_empty() {
        keys.push((Key::Dashed(LEG.stroke_width(2)), "leg change".into()));
    }
    let color = BAND.mix(0.30);
    let mut pts: Vec<(f64, f64)> = e.t_h.iter().zip(e.p95).map(|(a, b)| (*a, *b)).collect();
    pts.extend(e.t_h.iter().zip(e.p05).rev().map(|(a, b)| (*a, *b)));
    chart.draw_series(std::iter::once(Polygon::new(pts, color.filled())))?;
    keys.push((Key::Fill(color), "p05–p95 of runs".into()));
    for (_, p) in e.runs {
        chart.draw_series(LineSeries::new(
            p.iter().copied(),
            RUN.mix(0.6).stroke_width(1),
        ))?;
    }
    if !e.runs.is_empty() {
        keys.push((
            Key::Line(RUN.mix(0.6).stroke_width(1)),
            format!(
                "runs {}",
                e.runs
                    .iter()
                    .map(|(r, _)| r.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    let pts = |v: &[f64]| {
        e.t_h
            .iter()
            .zip(v)
            .filter(|(_, y)| y.is_finite())
            .map(|(a, b)| (*a, *b))
            .collect::<Vec<_>>()
    };
    chart.draw_series(LineSeries::new(pts(e.p99), P99.stroke_width(2)))?;
    chart.draw_series(LineSeries::new(pts(e.p01), P99.stroke_width(2)))?;
    keys.push((Key::Line(P99.stroke_width(2)), "p01 and p99".into()));
    // The mean under the median, dashed, so that where they coincide both show.
    let dashed = MEAN.stroke_width(3);
    chart.draw_series(DashedLineSeries::new(pts(e.mean), 10, 7, dashed))?;
    keys.push((Key::Dashed(dashed), "mean".into()));
    chart.draw_series(LineSeries::new(pts(e.p50), MEDIAN.stroke_width(2)))?;
    keys.push((Key::Line(MEDIAN.stroke_width(2)), "median (p50)".into()));
    for (from, values) in e.limits {
        for v in values.iter().filter(|v| v.is_finite()) {
            chart.draw_series(LineSeries::new(
                [(from.max(x0), *v), (x1, *v)],
                LIMIT.stroke_width(2),
            ))?;
        }
    }
    if let Some((from, values)) = e.limits.first() {
        keys.push((
            Key::Line(LIMIT.stroke_width(2)),
            format!(
                "limit {} from {} h",
                values.iter().map(tick).collect::<Vec<_>>().join(", "),
                tick(from)
            ),
        ));
    }
    draw_key(&key, &keys)
}

/// Error envelope over time: p05–p95 band, p01 and p99, median and (dashed) mean lines.
pub fn envelope(
    dir: &Path,
    stem: &str,
    title: &str,
    y_desc: &str,
    e: &Envelope,
) -> Result<(String, String), String> {
    both!(
        dir,
        stem,
        (ENVELOPE_CHART + KEY_STRIP, SIZE.1),
        |root: &DrawingArea<_, _>| envelope_chart(root, title, y_desc, e)
    )
}

fn hist_cdf_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_desc: &str,
    sorted: &[f64],
    limits: &[f64],
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(title, text(24))?;
    let panels = root.split_evenly((1, 2));
    let n = sorted.len().max(1);
    // √n bins, at least 10, at most 50, over [min, max] of the data exactly; the axis reaches
    // one bin beyond on each side so that the edge bins show whole.
    let bins = ((n as f64).sqrt().round() as usize).clamp(10, 50);
    let (lo, hi) = match (sorted.first(), sorted.last()) {
        (Some(a), Some(b)) if b > a => (*a, *b),
        (Some(a), _) => (a - a.abs().max(1.0) * 0.05, a + a.abs().max(1.0) * 0.05),
        _ => (0.0, 1.0),
    };
    let w = (hi - lo) / bins as f64;
    // The axis also reaches every limit a run is judged against, so that each is drawn.
    let (x0, x1) = limits
        .iter()
        .filter(|l| l.is_finite())
        .fold((lo - w, hi + w), |(a, b), l| (a.min(l - w), b.max(l + w)));
    let mut counts = vec![0usize; bins];
    for v in sorted {
        let i = (((v - lo) / w) as usize).min(bins - 1);
        counts[i] += 1;
    }
    let top = (*counts.iter().max().unwrap_or(&1) as f64 * 1.25)
        .ceil()
        .max(2.0);
    let mut h = ChartBuilder::on(&panels[0])
        .margin(14)
        .margin_right(30)
        .x_label_area_size(56)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, 0.0..top)?;
    // Counts are whole numbers: label only the integer ticks, without ".0".
    let count = |v: &f64| {
        if (v - v.round()).abs() < 1e-9 {
            format!("{}", v.round() as i64)
        } else {
            String::new()
        }
    };
    h.configure_mesh()
        .x_desc(x_desc)
        .y_desc("runs per bin")
        .label_style(text(16))
        .axis_desc_style(text(18))
        .x_labels(6)
        .x_label_formatter(&tick)
        .y_label_formatter(&count)
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    let bar = |i: usize, c: usize| {
        let a = lo + i as f64 * w;
        [(a, 0.0), (a + w, c as f64)]
    };
    h.draw_series(
        counts
            .iter()
            .enumerate()
            .map(|(i, c)| Rectangle::new(bar(i, *c), BAND.mix(0.6).filled())),
    )?
    .label(format!("histogram, {n} runs"))
    .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 24, y + 6)], BAND.mix(0.6).filled()));
    // Outlines, so that neighbouring bars of equal height stay apart.
    h.draw_series(
        counts
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(|(i, c)| Rectangle::new(bar(i, *c), RGBColor(30, 70, 140).stroke_width(1))),
    )?;
    for (i, l) in limits.iter().filter(|l| l.is_finite()).enumerate() {
        let s = h.draw_series(LineSeries::new(
            [(*l, 0.0), (*l, top)],
            LIMIT.stroke_width(2),
        ))?;
        if i == 0 {
            s.label("limit").legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], LIMIT.stroke_width(2))
            });
        }
    }
    legend(&mut h, histogram_key_corner(&counts))?;

    let mut c = ChartBuilder::on(&panels[1])
        .margin(14)
        .margin_right(30)
        .x_label_area_size(56)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, 0.0..1.0)?;
    c.configure_mesh()
        .x_desc(x_desc)
        .y_desc("fraction of runs ≤ x")
        .label_style(text(16))
        .axis_desc_style(text(18))
        .x_labels(6)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()?;
    let mut steps = vec![(x0, 0.0)];
    for (i, v) in sorted.iter().enumerate() {
        steps.push((*v, i as f64 / n as f64));
        steps.push((*v, (i + 1) as f64 / n as f64));
    }
    steps.push((x1, 1.0));
    line(&mut c, steps, BAND.stroke_width(2), "empirical CDF")?;
    for (p, color, label) in [(0.5, MEDIAN, "p50"), (0.95, MEAN, "p95")] {
        let q = crate::stats::percentile_sorted(sorted, p);
        line(
            &mut c,
            vec![(q, 0.0), (q, p), (x0, p)],
            color.stroke_width(1),
            &format!("{label} = {}", super::doc::num(q)),
        )?;
    }
    for l in limits.iter().filter(|l| l.is_finite()) {
        let passing = sorted.iter().filter(|v| *v <= l).count() as f64 / n as f64;
        line(
            &mut c,
            vec![(*l, 0.0), (*l, 1.0)],
            LIMIT.stroke_width(2),
            &format!("limit {}: {:.1} % of runs ≤ it", tick(l), 100.0 * passing),
        )?;
    }
    legend(
        &mut c,
        cdf_key_corner(
            sorted,
            x0,
            x1,
            3 + limits.iter().filter(|l| l.is_finite()).count(),
        ),
    )
}

/// The upper corner of the histogram whose bars are lower (its top has 20 % headroom above
/// the tallest bar, the legend's height): the legend does not cover a bar.
pub fn histogram_key_corner(counts: &[usize]) -> SeriesLabelPosition {
    let side = (counts.len() * 2).div_ceil(5);
    let max = |c: &[usize]| c.iter().copied().max().unwrap_or(0);
    if max(&counts[..side.min(counts.len())]) < max(&counts[counts.len().saturating_sub(side)..]) {
        SeriesLabelPosition::UpperLeft
    } else {
        SeriesLabelPosition::UpperRight
    }
}

/// The corner of the CDF panel (lower right or upper left) the empirical CDF crosses least
/// under a legend of `entries` lines (each about 7 % of the height, the box 55 % of the width).
pub fn cdf_key_corner(sorted: &[f64], x0: f64, x1: f64, entries: usize) -> SeriesLabelPosition {
    let n = sorted.len().max(1) as f64;
    let f = |x: f64| sorted.iter().filter(|v| **v <= x).count() as f64 / n;
    let (w, h) = (0.55 * (x1 - x0), (0.07 * entries as f64 + 0.05).min(0.9));
    // The CDF over [a, b] spans [F(a), F(b)]: its overlap with the box's heights [lo, hi].
    let overlap = |a: f64, b: f64, lo: f64, hi: f64| (f(b).min(hi) - f(a).max(lo)).max(0.0);
    if overlap(x0, x0 + w, 1.0 - h, 1.0) < overlap(x1 - w, x1, 0.0, h) {
        SeriesLabelPosition::UpperLeft
    } else {
        SeriesLabelPosition::LowerRight
    }
}

/// Histogram and empirical CDF side by side of one per-run quantity (sorted, finite), with a
/// vertical line at each limit the runs are judged against (none: `&[]`).
pub fn hist_cdf(
    dir: &Path,
    stem: &str,
    title: &str,
    x_desc: &str,
    sorted: &[f64],
    limits: &[f64],
) -> Result<(String, String), String> {
    both!(dir, stem, (1200, 560), |root: &DrawingArea<_, _>| {
        hist_cdf_chart(root, title, x_desc, sorted, limits)
    })
}

/// Width of the scatter's square chart; its legend takes the strip to the right.
const SCATTER_SQUARE: u32 = 800;

/// What the scatter plot overlays.
pub struct ScatterOverlay {
    pub cep: f64,
    pub r95: f64,
    pub mean_north: f64,
    pub mean_east: f64,
    pub major_1sigma: f64,
    pub minor_1sigma: f64,
    pub orientation_deg: f64,
}

fn scatter_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    unit: &str,
    north: &[f64],
    east: &[f64],
    o: &ScatterOverlay,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    // The chart on a square on the left, its legend beside it: no legend over the points.
    let (root, key) = root.split_horizontally(SCATTER_SQUARE);
    let k95 = crate::stats::position::ellipse_scale(0.95);
    let reach = north
        .iter()
        .chain(east)
        .map(|v| v.abs())
        .chain([
            o.r95,
            o.mean_north.abs() + k95 * o.major_1sigma,
            o.mean_east.abs() + k95 * o.major_1sigma,
        ])
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        * 1.08;
    let reach = if reach > 0.0 { reach } else { 1.0 };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, text(24))
        .margin(16)
        .margin_right(30)
        .x_label_area_size(56)
        .y_label_area_size(80)
        .build_cartesian_2d(-reach..reach, -reach..reach)?;
    chart
        .configure_mesh()
        .x_desc(format!("east error ({unit})"))
        .y_desc(format!("north error ({unit})"))
        .label_style(text(17))
        .axis_desc_style(text(19))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    chart.draw_series(
        east.iter()
            .zip(north)
            .map(|(x, y)| Circle::new((*x, *y), 3, BAND.mix(0.7).filled())),
    )?;
    let circle = |r: f64| {
        (0..=180)
            .map(move |i| {
                let a = i as f64 * std::f64::consts::TAU / 180.0;
                (r * a.sin(), r * a.cos())
            })
            .collect::<Vec<_>>()
    };
    line(
        &mut chart,
        circle(o.cep),
        MEDIAN.stroke_width(2),
        &format!("CEP {} {unit} (50 %)", super::doc::num(o.cep)),
    )?;
    line(
        &mut chart,
        circle(o.r95),
        MEAN.stroke_width(2),
        &format!("R95 {} {unit}", super::doc::num(o.r95)),
    )?;
    let th = o.orientation_deg.to_radians();
    let (st, ct) = th.sin_cos();
    let ellipse: Vec<(f64, f64)> = (0..=180)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 180.0;
            let (u, v) = (
                k95 * o.major_1sigma * a.cos(),
                k95 * o.minor_1sigma * a.sin(),
            );
            // Major axis along azimuth θ: north = u cos θ − v sin θ, east = u sin θ + v cos θ.
            (
                o.mean_east + u * st + v * ct,
                o.mean_north + u * ct - v * st,
            )
        })
        .collect();
    let green = RGBColor(0, 140, 60).stroke_width(2);
    line(&mut chart, ellipse, green, "")?;
    // The legend, drawn on the strip beside the chart.
    let entries: [(Option<ShapeStyle>, String); 4] = [
        (None, format!("final error of each run ({})", north.len())),
        (
            Some(MEDIAN.stroke_width(2)),
            format!("CEP {} {unit} (50 %)", super::doc::num(o.cep)),
        ),
        (
            Some(MEAN.stroke_width(2)),
            format!("R95 {} {unit}", super::doc::num(o.r95)),
        ),
        (
            Some(green),
            "95 % error ellipse (fitted normal)".to_string(),
        ),
    ];
    for (i, (style, label)) in entries.iter().enumerate() {
        let y = 90 + 34 * i as i32;
        match style {
            None => key.draw(&Circle::new((22, y), 4, BAND.mix(0.7).filled()))?,
            Some(st) => key.draw(&PathElement::new(vec![(8, y), (36, y)], *st))?,
        }
        key.draw(&Text::new(label.clone(), (46, y - 10), text(17)))?;
    }
    Ok(())
}

/// North/east scatter of final errors with CEP and R95 circles and the 95 % ellipse.
pub fn scatter(
    dir: &Path,
    stem: &str,
    title: &str,
    unit: &str,
    north: &[f64],
    east: &[f64],
    o: &ScatterOverlay,
) -> Result<(String, String), String> {
    both!(
        dir,
        stem,
        (SCATTER_SQUARE + 360, 800),
        |root: &DrawingArea<_, _>| { scatter_chart(root, title, unit, north, east, o) }
    )
}

/// One input's row of a tornado chart: SRC and Spearman ρ as (value, lo, hi) of their 95 %
/// intervals (NaN where undefined).
pub struct TornadoBar {
    pub name: String,
    pub src: (f64, f64, f64),
    pub rho: (f64, f64, f64),
}

/// An interval that holds 0: the bar or dot is drawn hollow (not distinguishable from noise).
fn holds_zero(v: (f64, f64, f64)) -> bool {
    v.1 <= 0.0 && 0.0 <= v.2
}

fn tornado_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    bars: &[TornadoBar],
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    // The chart above, its legend in a strip below it: no legend over the bottom rows.
    let height = root.dim_in_pixel().1 as i32;
    let (root, key) = root.split_vertically(height - TORNADO_KEY_STRIP);
    let k = bars.len().max(1) as i32;
    let m = bars
        .iter()
        .flat_map(|b| [b.src.0, b.src.1, b.src.2, b.rho.0, b.rho.1, b.rho.2])
        .filter(|v| v.is_finite())
        .map(|v| v.abs())
        .fold(0.0, f64::max)
        .clamp(0.05, 1.0)
        * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, text(22))
        .margin(16)
        .x_label_area_size(56)
        .y_label_area_size(330)
        // An integer range a..b has b − a + 1 segments: k rows need 0..k − 1.
        .build_cartesian_2d(-m..m, (0..(k - 1).max(0)).into_segmented())?;
    chart
        .configure_mesh()
        .x_desc("standardised regression coefficient / Spearman ρ (−)")
        .x_label_formatter(&tick)
        .label_style(text(16))
        .axis_desc_style(text(18))
        .y_labels(k as usize)
        .y_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => bars
                .get((k - 1 - i) as usize)
                .map(|b| b.name.clone())
                .unwrap_or_default(),
            _ => String::new(),
        })
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    let clip = |x: f64| x.clamp(-m, m);
    // Largest effect at the top: rank 1 goes to segment k − 1. A bar whose interval holds 0
    // is an outline only, so that noise does not read as a finding.
    chart
        .draw_series(
            bars.iter()
                .enumerate()
                .filter(|(_, b)| b.src.0.is_finite())
                .map(|(i, b)| {
                    let seg = k - 1 - i as i32;
                    let style = if holds_zero(b.src) {
                        BAND.stroke_width(2)
                    } else {
                        BAND.mix(0.75).filled()
                    };
                    let mut r = Rectangle::new(
                        [
                            (0.0, SegmentValue::Exact(seg)),
                            (b.src.0, SegmentValue::Exact(seg + 1)),
                        ],
                        style,
                    );
                    r.set_margin(6, 6, 0, 0);
                    r
                }),
        )?
        .label("SRC (hollow: 95 % interval covers 0, noise)")
        .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 24, y + 6)], BAND.mix(0.75).filled()));
    // The intervals as whiskers through the middle of each row.
    chart.draw_series(
        bars.iter()
            .enumerate()
            .filter(|(_, b)| b.src.1.is_finite() && b.src.2.is_finite())
            .map(|(i, b)| {
                PathElement::new(
                    vec![
                        (clip(b.src.1), SegmentValue::CenterOf(k - 1 - i as i32)),
                        (clip(b.src.2), SegmentValue::CenterOf(k - 1 - i as i32)),
                    ],
                    BLACK.stroke_width(2),
                )
            }),
    )?;
    chart.draw_series(
        bars.iter()
            .enumerate()
            .filter(|(_, b)| b.rho.1.is_finite() && b.rho.2.is_finite())
            .map(|(i, b)| {
                PathElement::new(
                    vec![
                        (clip(b.rho.1), SegmentValue::CenterOf(k - 1 - i as i32)),
                        (clip(b.rho.2), SegmentValue::CenterOf(k - 1 - i as i32)),
                    ],
                    MEAN.stroke_width(1),
                )
            }),
    )?;
    chart
        .draw_series(
            bars.iter()
                .enumerate()
                .filter(|(_, b)| b.rho.0.is_finite())
                .map(|(i, b)| {
                    let style = if holds_zero(b.rho) {
                        MEAN.stroke_width(2)
                    } else {
                        MEAN.filled()
                    };
                    Circle::new(
                        (b.rho.0, SegmentValue::CenterOf(k - 1 - i as i32)),
                        6,
                        style,
                    )
                }),
        )?
        .label("Spearman ρ (ring: interval covers 0)")
        .legend(|(x, y)| Circle::new((x + 12, y), 6, MEAN.filled()));
    // The two keys side by side, under the x axis's label.
    let y = TORNADO_KEY_STRIP / 2;
    key.draw(&Rectangle::new(
        [(40, y - 7), (68, y + 7)],
        BAND.mix(0.75).filled(),
    ))?;
    key.draw(&Text::new(
        "SRC (hollow: 95 % interval covers 0, noise)",
        (78, y - 9),
        text(16),
    ))?;
    key.draw(&Circle::new((560, y), 6, MEAN.filled()))?;
    key.draw(&Text::new(
        "Spearman ρ (ring: interval covers 0)",
        (576, y - 9),
        text(16),
    ))?;
    Ok(())
}

/// Height of the strip under a tornado chart that holds its legend (px).
const TORNADO_KEY_STRIP: i32 = 36;

/// Tornado chart: inputs in rank order (largest first, at the top), SRC bars, ρ dots, their
/// 95 % intervals as whiskers; a bar or dot whose interval covers 0 is drawn hollow.
pub fn tornado(
    dir: &Path,
    stem: &str,
    title: &str,
    bars: &[TornadoBar],
) -> Result<(String, String), String> {
    let h = (140 + 44 * bars.len() as u32).max(320);
    both!(dir, stem, (1100, h), |root: &DrawingArea<_, _>| {
        tornado_chart(root, title, bars)
    })
}

/// One series of [`pass_probability_vs_level`]: a label and (level, probability, lo, hi).
pub struct LevelSeries {
    pub label: String,
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// A sweep's pass probability against the first variable's level, with its 95 %
/// Clopper–Pearson interval as bars, one series per level of the other variable, and the
/// required probability as a dashed line.
pub fn pass_probability_vs_level(
    dir: &Path,
    stem: &str,
    x_label: &str,
    series: &[LevelSeries],
    required: Option<f64>,
) -> Result<(String, String), String> {
    both!(dir, stem, SIZE, |root: &DrawingArea<_, _>| {
        level_chart(root, x_label, series, required)
    })
}

fn level_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    x_label: &str,
    series: &[LevelSeries],
    required: Option<f64>,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    const COLORS: [RGBColor; 6] = [
        RGBColor(66, 133, 244),
        RGBColor(200, 40, 40),
        RGBColor(20, 140, 60),
        RGBColor(150, 80, 200),
        RGBColor(230, 140, 20),
        RGBColor(20, 20, 20),
    ];
    let (x0, x1) = span(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, _) = span(
        series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.2))
            .chain(required),
    );
    let y0 = y0.clamp(0.0, 0.99);
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(root)
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .caption(
            "Pass probability by cell (95 % Clopper–Pearson bars)",
            text(22),
        )
        .build_cartesian_2d(x0..x1, y0..1.0)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("pass probability")
        .label_style(text(15))
        .draw()?;
    if let Some(r) = required {
        chart.draw_series(DashedLineSeries::new(
            vec![(x0, r), (x1, r)],
            6,
            4,
            BLACK.stroke_width(1),
        ))?;
    }
    for (i, s) in series.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                s.points.iter().map(|p| (p.0, p.1)),
                c.stroke_width(2),
            ))?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart.draw_series(
            s.points
                .iter()
                .map(|p| ErrorBar::new_vertical(p.0, p.2, p.1, p.3, c.filled(), 8)),
        )?;
    }
    if series.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerLeft)
            .label_font(text(14))
            .draw()?;
    }
    Ok(())
}

/// A sweep of two variables as a heat map: one cell per (x level, y level), coloured by the
/// pass probability (white at the required probability's lower neighbour, blue for pass,
/// red below the requirement) and labelled with P and its lower 95 % bound; with a
/// `frontier` (its (x, y) combinations), the feasible frontier drawn over it.
pub fn pass_probability_heat_map(
    dir: &Path,
    stem: &str,
    x_label: &str,
    y_label: &str,
    cells: &[(f64, f64, f64, f64)],
    required: Option<f64>,
    frontier: &[(f64, f64)],
) -> Result<(String, String), String> {
    both!(dir, stem, SIZE, |root: &DrawingArea<_, _>| {
        heat_map_chart(root, x_label, y_label, cells, required, frontier)
    })
}

/// Where `v` sits on an axis of segments, one per level in `levels` (ascending), centre of
/// segment k at k: linear between the neighbouring levels' centres (a refined level between
/// the grid's), clamped to the outer centres.
pub fn level_position(levels: &[f64], v: f64) -> f64 {
    match levels.iter().position(|l| *l >= v) {
        None => levels.len().saturating_sub(1) as f64,
        Some(0) => 0.0,
        Some(k) => {
            let (a, b) = (levels[k - 1], levels[k]);
            (k - 1) as f64 + (v - a) / (b - a)
        }
    }
}

/// The corners of the staircase that bounds the union of the boxes below and left of each
/// point (the region a monotone pass probability makes feasible, given the points): the
/// points in ascending x (descending y, as frontier points are), with the inner corner
/// (xₖ, yₖ₊₁) between each pair.
pub fn frontier_staircase(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Vec::new();
    for (k, &(x, y)) in p.iter().enumerate() {
        out.push((x, y));
        if let Some(&(_, y_next)) = p.get(k + 1) {
            out.push((x, y_next));
        }
    }
    out
}

fn heat_map_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    x_label: &str,
    y_label: &str,
    cells: &[(f64, f64, f64, f64)],
    required: Option<f64>,
    frontier: &[(f64, f64)],
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let mut xs: Vec<f64> = cells.iter().map(|c| c.0).collect();
    let mut ys: Vec<f64> = cells.iter().map(|c| c.1).collect();
    for v in [&mut xs, &mut ys] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    root.fill(&WHITE)?;
    let (nx, ny) = (xs.len().max(1) as i32, ys.len().max(1) as i32);
    // One segment per level (an integer range a..b has b − a + 1 segments), each labelled once
    // at its centre with the level as written.
    let mut chart = ChartBuilder::on(root)
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .caption("Pass probability by cell (P; lower 95 % bound)", text(22))
        .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())?;
    let (xl, yl) = (xs.clone(), ys.clone());
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(xs.len())
        .y_labels(ys.len())
        .x_label_formatter(&move |v| level_label(&xl, v))
        .y_label_formatter(&move |v| level_label(&yl, v))
        .label_style(text(15))
        .axis_desc_style(text(17))
        .draw()?;
    let req = required.unwrap_or(0.95);
    let centred = text(16).pos(Pos::new(HPos::Center, VPos::Center));
    for &(x, y, p, lo) in cells {
        let (i, j) = (
            xs.iter().position(|v| *v == x).unwrap_or(0) as i32,
            ys.iter().position(|v| *v == y).unwrap_or(0) as i32,
        );
        // Meets (lower bound ≥ required): blue, deeper with margin; otherwise red.
        let color = if lo >= req {
            let t = ((lo - req) / (1.0 - req).max(1e-9)).clamp(0.0, 1.0);
            RGBColor(
                (200.0 - 134.0 * t) as u8,
                (220.0 - 87.0 * t) as u8,
                255 - (11.0 * t) as u8,
            )
        } else {
            let t = ((req - lo) / req.max(1e-9) * 4.0).clamp(0.0, 1.0);
            RGBColor(255, (200.0 - 160.0 * t) as u8, (200.0 - 160.0 * t) as u8)
        };
        let mut r = Rectangle::new(
            [
                (SegmentValue::Exact(i), SegmentValue::Exact(j)),
                (SegmentValue::Exact(i + 1), SegmentValue::Exact(j + 1)),
            ],
            color.filled(),
        );
        r.set_margin(2, 2, 2, 2);
        chart.draw_series(std::iter::once(r))?;
        chart.draw_series(std::iter::once(Text::new(
            format!("{:.3}; {:.3}", p, lo),
            (SegmentValue::CenterOf(i), SegmentValue::CenterOf(j)),
            centred.clone(),
        )))?;
    }
    if !frontier.is_empty() {
        // In the plotting area's pixels: segment k spans [k, k + 1)·width/n, so a position p
        // (centre of segment k at k) sits at (p + 0.5)·width/n; y grows upwards.
        let area = chart.plotting_area().strip_coord_spec();
        let (w, h) = area.dim_in_pixel();
        let px = |(x, y): (f64, f64)| -> (i32, i32) {
            let fx = (level_position(&xs, x) + 0.5) / nx as f64;
            let fy = (level_position(&ys, y) + 0.5) / ny as f64;
            (
                (fx * w as f64).round() as i32,
                ((1.0 - fy) * h as f64).round() as i32,
            )
        };
        // The staircase, closed to the plot's left and bottom edges: the region it bounds.
        let mut line: Vec<(i32, i32)> = frontier_staircase(frontier).into_iter().map(px).collect();
        if let (Some(&(_, y_first)), Some(&(x_last, _))) = (line.first(), line.last()) {
            line.insert(0, (0, y_first));
            line.push((x_last, h as i32));
        }
        area.draw(&PathElement::new(line, BLACK.stroke_width(3)))?;
        for p in frontier {
            area.draw(&Circle::new(px(*p), 6, BLACK.filled()))?;
        }
    }
    Ok(())
}

/// The level of segment `v`, written as an axis tick ("0.5", not "0.5000"); labels only at
/// segment centres.
fn level_label(levels: &[f64], v: &SegmentValue<i32>) -> String {
    match v {
        SegmentValue::CenterOf(i) => levels
            .get(*i as usize)
            .map(|l| super::doc::tick(*l))
            .unwrap_or_default(),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_position_is_linear_between_the_neighbouring_levels_centres() {
        // Levels 5, 10, 20 at centres 0, 1, 2: 14.25 is 42.5 % of the way from 10 to 20.
        let levels = [5.0, 10.0, 20.0];
        assert_eq!(level_position(&levels, 5.0), 0.0);
        assert_eq!(level_position(&levels, 10.0), 1.0);
        assert!((level_position(&levels, 14.25) - 1.425).abs() < 1e-12);
        assert_eq!(level_position(&levels, 2.0), 0.0);
        assert_eq!(level_position(&levels, 40.0), 2.0);
    }

    #[test]
    fn frontier_staircase_bounds_the_union_of_the_points_lower_left_boxes() {
        // Points (1, 3), (2, 2), (3, 1) (given out of order): the union of [·, x] × [·, y] has
        // the outer corners at the points and the inner corners (1, 2), (2, 1).
        let s = frontier_staircase(&[(2.0, 2.0), (3.0, 1.0), (1.0, 3.0)]);
        assert_eq!(
            s,
            vec![(1.0, 3.0), (1.0, 2.0), (2.0, 2.0), (2.0, 1.0), (3.0, 1.0)]
        );
        assert_eq!(frontier_staircase(&[(1.0, 1.0)]), vec![(1.0, 1.0)]);
    }
}
