//! A small document model rendered twice: as Markdown (`report.md`) and as one standalone
//! HTML page (`report.html`, images inlined as data URIs, no external files).

use std::path::Path;

#[derive(Debug, Clone)]
pub enum Block {
    Heading(usize, String),
    Paragraph(String),
    List(Vec<String>),
    Table {
        header: Vec<String>,
        rows: Vec<Vec<String>>,
    },
    /// A PNG (path relative to the report) with its SVG twin and a caption.
    Figure {
        png: String,
        svg: String,
        /// What the image shows, for the `alt` text.
        alt: String,
        /// How to read it, shown under the figure.
        caption: String,
    },
}

/// Four significant figures, plain notation in the usual range: what the report prints for
/// every number (the tests compare with the Parquet values to that precision).
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return "—".to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        return format!("{x:.3e}");
    }
    let decimals = (3 - mag).max(0) as usize;
    format!("{x:.decimals$}")
}

pub fn opt(x: Option<f64>) -> String {
    x.map_or("—".to_string(), num)
}

/// An axis tick: at most 6 significant digits, no trailing zeros ("2", not "2.0"), and never
/// "-0".
pub fn tick(x: f64) -> String {
    if !x.is_finite() {
        return String::new();
    }
    let x = if x.abs() < 1e-12 * (1.0 + x.abs()) {
        0.0
    } else {
        x
    };
    crate::sampling::dist::display_number(x)
}

/// "[lo, hi]" or "—".
pub fn interval(lo: Option<f64>, hi: Option<f64>) -> String {
    match (lo, hi) {
        (None, None) => "—".to_string(),
        _ => format!("[{}, {}]", opt(lo), opt(hi)),
    }
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

pub fn to_markdown(blocks: &[Block]) -> String {
    let mut out = String::new();
    for b in blocks {
        match b {
            Block::Heading(level, t) => out.push_str(&format!("{} {t}\n\n", "#".repeat(*level))),
            Block::Paragraph(t) => out.push_str(&format!("{t}\n\n")),
            Block::List(items) => {
                for i in items {
                    out.push_str(&format!("- {i}\n"));
                }
                out.push('\n');
            }
            Block::Table { header, rows } => {
                out.push_str(&format!(
                    "| {} |\n",
                    header
                        .iter()
                        .map(|h| md_cell(h))
                        .collect::<Vec<_>>()
                        .join(" | ")
                ));
                out.push_str(&format!("|{}\n", "---|".repeat(header.len())));
                for r in rows {
                    out.push_str(&format!(
                        "| {} |\n",
                        r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | ")
                    ));
                }
                out.push('\n');
            }
            Block::Figure {
                png,
                svg,
                alt,
                caption,
            } => {
                out.push_str(&format!(
                    "![{alt}]({png})\n\n*{caption}* ([SVG]({svg}))\n\n"
                ));
            }
        }
    }
    out
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Inline `code` and **bold** of the Markdown text, in HTML.
fn inline(s: &str) -> String {
    let mut out = String::new();
    for (i, part) in esc(s).split('`').enumerate() {
        if i % 2 == 1 {
            out.push_str(&format!("<code>{part}</code>"));
        } else {
            for (j, p) in part.split("**").enumerate() {
                if j % 2 == 1 {
                    out.push_str(&format!("<b>{p}</b>"));
                } else {
                    out.push_str(p);
                }
            }
        }
    }
    out
}

/// Tables scroll inside their own box (`.tw`) when wider than the text column, so the page
/// never gets a horizontal scrollbar; number and interval cells (`td.n`) do not wrap, so an
/// interval "[a, b]" stays on one line, and stand right-aligned; text cells wrap, left-aligned.
const STYLE: &str = "body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}\
.tw{overflow-x:auto;max-width:100%;margin:0.5em 0 1.5em}\
table{border-collapse:collapse;font-size:0.85em}th,td{border:1px solid #bbb;padding:3px 7px;text-align:left}td.n{white-space:nowrap;text-align:right}\
th{background:#eee;white-space:normal;vertical-align:bottom}td:first-child,th:first-child{text-align:left}\
figure{margin:1em 0 2em}img{max-width:100%;height:auto}\
figcaption{color:#444;font-size:0.9em;max-width:60em}code{background:#f3f3f3;padding:0 3px}\
nav.toc{background:#f6f6f6;border:1px solid #ddd;padding:0.5em 1em;margin:1em 0 2em;font-size:0.9em}\
nav.toc ul{margin:0.2em 0;padding-left:1.4em}nav.toc ul ul{font-size:0.95em}";

/// The page, with each figure's PNG (read from `base`) inlined.
pub fn to_html(title: &str, blocks: &[Block], base: &Path) -> String {
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body>\n",
        esc(title)
    );
    let ids = anchors(blocks);
    // The contents go after the title and the summary paragraph under it.
    let toc_after = blocks
        .iter()
        .position(|b| matches!(b, Block::Heading(1, _)))
        .map(|h| match blocks.get(h + 1) {
            Some(Block::Paragraph(_)) => h + 1,
            _ => h,
        });
    for (i, b) in blocks.iter().enumerate() {
        match b {
            Block::Heading(level, t) => match &ids[i] {
                Some(id) => {
                    out.push_str(&format!("<h{level} id=\"{id}\">{}</h{level}>\n", inline(t)))
                }
                None => out.push_str(&format!("<h{level}>{}</h{level}>\n", inline(t))),
            },
            Block::Paragraph(t) => out.push_str(&format!("<p>{}</p>\n", inline(t))),
            Block::List(items) => {
                out.push_str("<ul>\n");
                for i in items {
                    out.push_str(&format!("<li>{}</li>\n", inline(i)));
                }
                out.push_str("</ul>\n");
            }
            Block::Table { header, rows } => {
                out.push_str("<div class=\"tw\"><table><thead><tr>");
                for h in header {
                    out.push_str(&format!("<th>{}</th>", inline(h)));
                }
                out.push_str("</tr></thead><tbody>\n");
                for r in rows {
                    out.push_str("<tr>");
                    for c in r {
                        let cls = if is_number_cell(c) {
                            " class=\"n\""
                        } else {
                            ""
                        };
                        out.push_str(&format!("<td{cls}>{}</td>", inline(c)));
                    }
                    out.push_str("</tr>\n");
                }
                out.push_str("</tbody></table></div>\n");
            }
            Block::Figure {
                png, alt, caption, ..
            } => {
                let src = match std::fs::read(base.join(png)) {
                    Ok(bytes) => format!("data:image/png;base64,{}", base64(&bytes)),
                    Err(_) => png.clone(),
                };
                out.push_str(&format!(
                    "<figure><img src=\"{src}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
                    esc(alt).replace('"', "&quot;"),
                    inline(caption)
                ));
            }
        }
        if Some(i) == toc_after {
            out.push_str(&contents(blocks, &ids));
        }
    }
    out.push_str("</body></html>\n");
    out
}

/// The anchor of every section heading (levels 2 and 3), from its words ("Key statistics" →
/// `key-statistics`), made unique with a suffix; None for other blocks.
pub fn anchors(blocks: &[Block]) -> Vec<Option<String>> {
    let mut seen: Vec<String> = Vec::new();
    blocks
        .iter()
        .map(|b| match b {
            Block::Heading(2 | 3, t) => {
                let mut slug = String::new();
                for c in t.chars() {
                    if c.is_alphanumeric() {
                        slug.extend(c.to_lowercase());
                    } else if !slug.ends_with('-') && !slug.is_empty() {
                        slug.push('-');
                    }
                }
                let base = slug.trim_end_matches('-').to_string();
                let base = if base.is_empty() {
                    "section".into()
                } else {
                    base
                };
                let mut id = base.clone();
                let mut n = 2;
                while seen.contains(&id) {
                    id = format!("{base}-{n}");
                    n += 1;
                }
                seen.push(id.clone());
                Some(id)
            }
            _ => None,
        })
        .collect()
}

/// The table of contents: a link to every level-2 section, its level-3 sections nested.
fn contents(blocks: &[Block], ids: &[Option<String>]) -> String {
    let mut out = String::from("<nav class=\"toc\"><b>Contents</b>\n<ul>\n");
    let mut open_sub = false;
    let mut any = false;
    for (b, id) in blocks.iter().zip(ids) {
        let (Block::Heading(level, t), Some(id)) = (b, id) else {
            continue;
        };
        let link = format!("<a href=\"#{id}\">{}</a>", inline(t));
        match level {
            2 => {
                if open_sub {
                    out.push_str("</ul>");
                    open_sub = false;
                }
                if any {
                    out.push_str("</li>\n");
                }
                out.push_str(&format!("<li>{link}"));
                any = true;
            }
            _ => {
                if !any {
                    continue;
                }
                if !open_sub {
                    out.push_str("<ul>");
                    open_sub = true;
                }
                out.push_str(&format!("<li>{link}</li>"));
            }
        }
    }
    if open_sub {
        out.push_str("</ul>");
    }
    if any {
        out.push_str("</li>\n");
    }
    out.push_str("</ul></nav>\n");
    out
}

/// A cell that is a number, an interval "[a, b]", "a / b" or "—": it must not wrap.
fn is_number_cell(c: &str) -> bool {
    let c = c.trim();
    c.starts_with('[')
        || c.split([' ', '/', ','])
            .filter(|w| !w.is_empty())
            .all(|w| w == "—" || w.parse::<f64>().is_ok())
}

/// Standard base64 (RFC 4648 §4) with padding.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let v = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(A[(v >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_and_number_formats() {
        assert_eq!(base64(b"Man"), "TWFu");
        assert_eq!(base64(b"Ma"), "TWE=");
        assert_eq!(base64(b"M"), "TQ==");
        assert_eq!(num(0.093_527), "0.09353");
        assert_eq!(num(5.03921), "5.039");
        assert_eq!(num(194.8004), "194.8");
        assert_eq!(num(123456.0), "123456");
        assert_eq!(num(-0.0028), "-0.002800");
        assert_eq!(num(1.5e-7), "1.500e-7");
    }

    #[test]
    fn html_has_a_contents_list_after_the_summary_linking_every_section_anchor() {
        let blocks = vec![
            Block::Heading(1, "gyromc report: x".into()),
            Block::Paragraph("Summary.".into()),
            Block::Heading(2, "Study".into()),
            Block::Heading(3, "What was simulated".into()),
            Block::Heading(2, "Key statistics of the per-run quantities".into()),
            Block::Heading(2, "Study".into()),
        ];
        let html = to_html("t", &blocks, Path::new("."));
        let toc = html.find("<nav class=\"toc\">").expect("contents");
        assert!(html.find("<p>Summary.</p>").unwrap() < toc);
        assert!(toc < html.find("<h2 id=\"study\">").unwrap());
        for id in [
            "study",
            "what-was-simulated",
            "key-statistics-of-the-per-run-quantities",
            "study-2",
        ] {
            assert!(html.contains(&format!("href=\"#{id}\"")), "{id}");
            assert!(html.contains(&format!("id=\"{id}\"")), "{id}");
        }
    }
}
