//! Config errors: every one names the file, the key path and what was expected.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{file}: cannot read: {source}")]
    Read {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: not valid TOML: {message}")]
    Syntax { file: PathBuf, message: String },
    #[error("{file}: `{key}`: {reason}")]
    Invalid {
        file: PathBuf,
        key: String,
        reason: String,
    },
    /// A command-line value that overrides the file's (`--runs 0`): the flag is to blame.
    #[error("{file}: {flag} {value}: {reason} (given on the command line; it overrides the file's `{key}`)")]
    Flag {
        file: PathBuf,
        flag: String,
        value: String,
        key: String,
        reason: String,
    },
    /// [`ConfigError::Invalid`] with the line and column (1-based) of the key in the file.
    #[error("{file}:{line}:{column}: `{key}`: {reason}")]
    Located {
        file: PathBuf,
        line: usize,
        column: usize,
        key: String,
        reason: String,
    },
}

impl ConfigError {
    /// The key path the error is about, when it is about one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ConfigError::Invalid { key, .. } | ConfigError::Located { key, .. } => Some(key),
            _ => None,
        }
    }

    /// Adds the line and column where the file `text` writes the key (or, for a key the file
    /// lacks, its section's header), when they can be found.
    pub fn located(self, text: &str) -> ConfigError {
        match self {
            ConfigError::Invalid { file, key, reason } => match locate(text, &key) {
                Some((line, column)) => ConfigError::Located {
                    file,
                    line,
                    column,
                    key,
                    reason,
                },
                None => ConfigError::Invalid { file, key, reason },
            },
            other => other,
        }
    }
}

/// Line and column (1-based) of key path `a.b[1].c` in TOML text: the header of its deepest
/// table written as `[a.b]` / `[[a.b]]` (the i-th for `[i]`), then the key's own line below it
/// (or the deepest part found, e.g. the header of a section whose key is missing). A text
/// search: inline tables and dotted keys resolve to the line of their outer key.
pub fn locate(text: &str, key_path: &str) -> Option<(usize, usize)> {
    // Segments without indices, and the index of each (0 when none).
    let segs: Vec<(String, usize)> = key_path
        .split('.')
        .map(|s| match s.split_once('[') {
            Some((k, rest)) => (
                k.to_string(),
                rest.trim_end_matches(']').parse().unwrap_or(0),
            ),
            None => (s.to_string(), 0),
        })
        .collect();
    let lines: Vec<&str> = text.lines().collect();
    let header_of = |l: &str| -> Option<String> {
        let t = l.trim();
        let t = t.split('#').next().unwrap_or("").trim();
        let inner = t
            .strip_prefix("[[")
            .and_then(|x| x.strip_suffix("]]"))
            .or_else(|| t.strip_prefix('[').and_then(|x| x.strip_suffix(']')))?;
        Some(
            inner
                .split('.')
                .map(str::trim)
                .collect::<Vec<_>>()
                .join("."),
        )
    };
    // The deepest header that is a prefix of the path.
    let mut best: Option<(usize, usize)> = None; // (line index, segments covered)
    for n in (1..=segs.len()).rev() {
        let name = segs[..n]
            .iter()
            .map(|s| s.0.as_str())
            .collect::<Vec<_>>()
            .join(".");
        let want = segs[n - 1].1;
        let mut seen = 0;
        for (i, l) in lines.iter().enumerate() {
            if header_of(l).as_deref() == Some(name.as_str()) {
                if seen == want {
                    best = Some((i, n));
                    break;
                }
                seen += 1;
            }
        }
        if best.is_some() {
            break;
        }
    }
    let (start, covered) = best.unwrap_or((0, 0));
    let from = if best.is_some() { start + 1 } else { 0 };
    if covered < segs.len() {
        let key = &segs[covered].0;
        for (i, l) in lines.iter().enumerate().skip(from) {
            if i > from && header_of(l).is_some() {
                break;
            }
            let t = l.trim_start();
            if let Some(rest) = t.strip_prefix(key.as_str()) {
                let rest = rest.trim_start();
                if rest.starts_with('=') || rest.starts_with('.') {
                    return Some((i + 1, l.len() - t.len() + 1));
                }
            }
        }
    }
    best.map(|(i, _)| (i + 1, 1))
}

#[cfg(test)]
mod tests {
    use super::locate;

    #[test]
    fn keys_are_located_below_their_section_headers() {
        let t = "[study]\nname = \"x\"\nruns = 3\n\n[compass]\n  pendulosity_n_m = { nominal = 1, tol_pct = 2 }\n[[vessel.legs]]\nspeed_kn = 1\n[[vessel.legs]]\nspeed_kn = 2\n";
        assert_eq!(locate(t, "study.runs"), Some((3, 1)));
        assert_eq!(locate(t, "compass.pendulosity_n_m"), Some((6, 3)));
        assert_eq!(locate(t, "compass.pendulosity_n_m.tol_pct"), Some((6, 3)));
        assert_eq!(locate(t, "vessel.legs[1].speed_kn"), Some((10, 1)));
        // A key the file lacks: its section's header.
        assert_eq!(locate(t, "compass.spin_momentum_n_m_s"), Some((5, 1)));
        assert_eq!(locate(t, "nothing.here"), None);
    }
}
