//! CSV copies of the tables (`gyromc report --format csv`), written without polars' CSV feature:
//! a header of column names, one line per row, nulls as empty fields, floats in Rust's
//! shortest round-trip form (reading them back gives the Parquet values exactly).

use polars::prelude::*;

fn field(v: AnyValue) -> String {
    match v {
        AnyValue::Null => String::new(),
        AnyValue::String(s) => quote(s),
        AnyValue::StringOwned(s) => quote(s.as_str()),
        AnyValue::Float64(x) => format!("{x}"),
        AnyValue::Float32(x) => format!("{x}"),
        AnyValue::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The frame as CSV text.
pub fn to_csv(df: &DataFrame) -> String {
    let cols = df.columns();
    let mut out = cols
        .iter()
        .map(|c| quote(c.name().as_str()))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for i in 0..df.height() {
        let line: Vec<String> = cols
            .iter()
            .map(|c| field(c.get(i).unwrap_or(AnyValue::Null)))
            .collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}
