//! A property test of the config loader: every shipped config (`configs/*.toml`,
//! `configs/designs/*.toml`), mutated — numbers changed (0, negative, huge, `nan`, `inf`,
//! 1e308, -0.0, …), values replaced by the wrong type, lines deleted, duplicated or moved,
//! random keys inserted, the text truncated, sections swapped, unicode inserted, and
//! `[sampling]`, `[[check]]`, `[earth]` and `[sweep]` sections appended — is loaded the way
//! `gyromc check` loads it (`sweep::parse`, as `app::load_any`) and the way `run`/`bench`
//! load a study (`study::parse_study`, as `app::load`). No case may panic; an error must name
//! the file; a loaded study goes through what `check` prints (`app::describe`, its memory
//! estimate) and its manifest serialisation. Nothing is simulated.
//!
//! Cases: [`DEFAULT_CASES`] by default, from a fixed seed; `PROPTEST_CASES=N` runs N cases
//! and `PROPTEST_RNG_SEED=S` another seed:
//! `PROPTEST_CASES=20000 cargo test --release --test suite fuzz_loader`.
//!
//! `GYROMC_FUZZ_TRACE=FILE` writes each case to FILE before loading it, so that a case that
//! aborts the process (an allocation failure is not a panic) or hangs is left behind.
//!
//! Below the property: one plain test per panic (or abort) the fuzzing found, with the
//! minimal config that triggered it (those of `[sampling]` sizes are in `faults`).

use gyromc::app;
use gyromc::study::{parse_study, Overrides};
use gyromc::sweep::{self, Loaded};
use gyromc::systems::REGISTRY;
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Cases run by `cargo test` (about 6 s in release on a 2-core machine, alone).
pub const DEFAULT_CASES: u32 = 20_000;
/// The seed of the default run (reproducible in CI); `PROPTEST_RNG_SEED` picks another.
const DEFAULT_SEED: u64 = 0x6779_726f_6d63;

/// One shipped config: its file name, text and the key paths of its numbers (for sweeps).
struct Shipped {
    name: String,
    text: String,
    numeric_paths: Vec<String>,
}

fn corpus() -> &'static [Shipped] {
    static CORPUS: OnceLock<Vec<Shipped>> = OnceLock::new();
    CORPUS.get_or_init(|| {
        let mut out = Vec::new();
        for dir in ["configs", "configs/designs"] {
            let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|e| e == "toml"))
                .collect();
            paths.sort();
            for p in paths {
                let text = std::fs::read_to_string(&p).unwrap();
                let table: toml::Table = toml::from_str(&text).unwrap();
                let mut numeric_paths = Vec::new();
                collect_paths(&table, "", &mut numeric_paths);
                out.push(Shipped {
                    name: p.to_string_lossy().into_owned(),
                    text,
                    numeric_paths,
                });
            }
        }
        assert!(out.len() >= 19, "too few shipped configs: {}", out.len());
        out
    })
}

/// Key paths (`a.b`, `a.legs[1].c`) of every number and every table of a parsed config.
fn collect_paths(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Integer(_) | toml::Value::Float(_) => out.push(path),
            toml::Value::Table(sub) => {
                out.push(path.clone());
                collect_paths(sub, &path, out);
            }
            toml::Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    if let toml::Value::Table(sub) = item {
                        collect_paths(sub, &format!("{path}[{i}]"), out);
                    }
                }
            }
            _ => {}
        }
    }
}

/// Keys written anywhere in the shipped configs (to insert in the wrong places).
fn known_keys() -> &'static [String] {
    static KEYS: OnceLock<Vec<String>> = OnceLock::new();
    KEYS.get_or_init(|| {
        let mut keys: Vec<String> = corpus()
            .iter()
            .flat_map(|c| c.text.lines())
            .filter_map(|l| {
                let (k, _) = l.split_once('=')?;
                let k = k.trim();
                (!k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
                    .then(|| k.to_string())
            })
            .collect();
        keys.sort();
        keys.dedup();
        keys
    })
}

// ---------------------------------------------------------------------------------------------
// Strategies

/// A number as a config may (or may not validly) spell it.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "0",
            "0.0",
            "-0.0",
            "-1",
            "1",
            "2",
            "-2.5",
            "0.5",
            "1e308",
            "-1e308",
            "1e-308",
            "5e-324",
            "1e9",
            "1e-9",
            "1e12",
            "nan",
            "-nan",
            "+nan",
            "inf",
            "-inf",
            "+inf",
            "4294967295",
            "4294967296",
            "9223372036854775807",
            "-9223372036854775808",
            "18446744073709551615",
            "1_000",
            "0x10",
            "0o7",
            "0b1",
            "1.",
            ".5",
            "1e",
            "--1",
            "360",
            "-360",
            "89.99",
            "88",
            "100",
            "1000000000000",
        ])
        .prop_map(str::to_string),
        any::<f64>().prop_map(|x| format!("{x:?}")),
        any::<i64>().prop_map(|x| x.to_string()),
        (-1e3..1e3f64).prop_map(|x| format!("{x}")),
        (0u32..100).prop_map(|x| x.to_string()),
    ]
}

/// A value of any TOML type, often the wrong one, sometimes a (bad) distribution table.
fn value() -> impl Strategy<Value = String> {
    let n = number;
    prop_oneof![
        number(),
        prop::sample::select(vec![
            "\"\"",
            "\"x\"",
            "\"normal\"",
            "\"settled\"",
            "\"electric\"",
            "\"marine\"",
            "\"theodolite\"",
            "\"ishlinsky\"",
            "\"latin_hypercube\"",
            "\"saltelli\"",
            "\"sobol\"",
            "\"reversal\"",
            "\"transit\"",
            "\"one_at_a_time\"",
            "true",
            "false",
            "[]",
            "[1, 2]",
            "[[1.0, 0.5], [0.5, 1.0]]",
            "[\"a\", \"b\"]",
            "[[]]",
            "{}",
            "{ a = 1 }",
            "1979-05-27T07:32:00Z",
            "07:32:00",
            "1979-05-27",
            "[{}]",
            "{ nominal = 1.0 }",
            "{ dist = \"fixed\" }",
            "{ dist = \"normal\" }",
        ])
        .prop_map(str::to_string),
        (n(), n()).prop_map(|(a, b)| format!("{{ dist = \"normal\", mean = {a}, std = {b} }}")),
        (n(), n()).prop_map(|(a, b)| format!("{{ dist = \"uniform\", low = {a}, high = {b} }}")),
        (n(), n(), n(), n()).prop_map(|(a, b, c, d)| format!(
            "{{ dist = \"truncated_normal\", mean = {a}, std = {b}, low = {c}, high = {d} }}"
        )),
        (n(), n())
            .prop_map(|(a, b)| format!("{{ dist = \"lognormal\", median = {a}, sigma_ln = {b} }}")),
        (n(), n(), any::<bool>()).prop_map(|(a, b, normal)| format!(
            "{{ nominal = {a}, tol_pct = {b}{} }}",
            if normal { ", dist = \"normal\"" } else { "" }
        )),
        (n(), n()).prop_map(|(a, b)| format!("{{ nominal = {a}, tol_abs = {b} }}")),
        (n(), n()).prop_map(|(a, b)| format!("[{a}, {b}]")),
        "\\PC{0,12}".prop_map(|s| format!("{s:?}")),
    ]
}

/// A key: one the shipped configs use, or an arbitrary one.
#[derive(Debug, Clone)]
enum Key {
    Known(Index),
    Any(String),
}

impl Key {
    fn name(&self) -> String {
        match self {
            Key::Known(i) => known_keys()[i.index(known_keys().len())].clone(),
            Key::Any(s) => s.clone(),
        }
    }
}

fn key() -> impl Strategy<Value = Key> {
    prop_oneof![
        4 => any::<Index>().prop_map(Key::Known),
        1 => "[a-z_]{1,12}".prop_map(Key::Any),
        1 => "\\PC{1,6}".prop_map(|s| Key::Any(format!("{s:?}"))),
    ]
}

/// A `[[check]]` statistic, valid or nearly so.
fn statistic() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "mean",
            "mean_se",
            "std",
            "rms",
            "min",
            "max",
            "p95",
            "p0",
            "p100",
            "p50",
            "p1000",
            "p",
            "p-5",
            "pé",
            "abs_p95",
            "abs_p95_deg",
            "p95_rad",
            "tol95_95",
            "tol0_0",
            "tol100_100",
            "abs_tol95_95",
            "abs_tol95_95_deg",
            "tol95",
            "tol_",
            "tol95_",
            "circular_mean",
            "circular_std",
            "circular_mean_rad",
            "abs_circular_mean",
            "pass_probability",
            "cep",
            "r95",
            "drms",
            "2drms",
            "",
        ])
        .prop_map(str::to_string),
        "[a-z0-9_]{0,10}",
    ]
}

fn metric() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "heading_error_deg",
            "heading_error_final_deg",
            "heading_error_rms_deg",
            "position_error_nmi",
            "settle_point_error_deg",
            "pass_settle_point_error",
            "settling_time_h",
            "latitude_error_nmi",
            "azimuth_error_arcsec",
            "",
            "compass.pendulosity_n_m",
            "vessel.start_latitude_deg",
        ])
        .prop_map(str::to_string),
        "[a-z_.]{0,16}",
    ]
}

/// A sweep level: mostly one a parameter can take, sometimes any number.
fn level() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (0.1..10.0f64).prop_map(|x| format!("{x:.3}")),
        1 => number(),
    ]
}

/// A section appended at the end of the text.
fn appended_section() -> impl Strategy<Value = String> {
    let n = number;
    prop_oneof![
        // [sampling]: a method, sometimes a correlation group over the file's own paths.
        (
            prop::sample::select(vec![
                "monte_carlo", "latin_hypercube", "sobol", "saltelli", "lhs", ""
            ]),
            prop::option::of((any::<Index>(), any::<Index>(), n(), any::<bool>()))
        )
            .prop_map(|(m, corr)| {
                let mut s = format!("\n[sampling]\nmethod = \"{m}\"\n");
                if let Some((a, b, r, square)) = corr {
                    s.push_str(&format!(
                        "[[sampling.correlation]]\nparameters = [\"@{}\", \"@{}\"]\nmatrix = {}\n",
                        a.index(1 << 16),
                        b.index(1 << 16),
                        if square {
                            format!("[[1.0, {r}], [{r}, 1.0]]")
                        } else {
                            format!("[[1.0, {r}]]")
                        }
                    ));
                }
                s
            }),
        // [[check]]
        (
            metric(),
            statistic(),
            prop::option::of(n()),
            prop::sample::select(vec!["below", "above", "both", "none"]),
            n(),
            prop::option::of(value())
        )
            .prop_map(|(m, st, t, lim, x, strict)| {
                let mut s = format!("\n[[check]]\nmetric = \"{m}\"\nstatistic = \"{st}\"\n");
                if let Some(t) = t {
                    s.push_str(&format!("time_h = {t}\n"));
                }
                match lim {
                    "below" => s.push_str(&format!("below = {x}\n")),
                    "above" => s.push_str(&format!("above = {x}\n")),
                    "both" => s.push_str(&format!("below = {x}\nabove = {x}\n")),
                    _ => {}
                }
                if let Some(v) = strict {
                    s.push_str(&format!("strict = {v}\n"));
                }
                s
            }),
        // [earth]
        (n(), n(), n()).prop_map(|(a, b, c)| format!(
            "\n[earth]\nrate_rad_s = {a}\nradius_m = {b}\ngravity_m_s2 = {c}\n"
        )),
        // [sweep] over the file's own numeric paths (`@k` picks the k-th), widths included;
        // the variables' paths are near one another (often the same parameter twice).
        (
            prop::sample::select(vec!["full_factorial", "one_at_a_time", "other"]),
            any::<Index>(),
            prop::collection::vec(
                (
                    0usize..3,
                    prop::sample::select(vec![
                        "", "", ".tol_pct", ".tol_abs", ".std", ".nominal", ".mean", "[0]",
                        ".", "..x"
                    ]),
                    prop_oneof![
                        prop::collection::vec(level(), 0..5).prop_map(|l| format!(
                            "levels = [{}]",
                            l.join(", ")
                        )),
                        (n(), n(), prop::sample::select(vec![
                            "0", "1", "2", "3", "5", "-1", "100000", "4294967296",
                            "1000000000000", "9223372036854775807", "2.5"
                        ]))
                            .prop_map(|(a, b, c)| format!("from = {a}\nto = {b}\ncount = {c}")),
                        n().prop_map(|a| format!("levels = [1.0]\nfrom = {a}")),
                    ]
                ),
                0..4
            ),
            prop::option::of((
                prop_oneof![metric(), Just("pass_settle_point_error".to_string())],
                prop::sample::select(vec!["", "below", "above", "abs_below", "below+above"]),
                n(),
                n()
            ))
        )
            .prop_map(|(design, base, vars, spec)| {
                let mut s = format!("\n[sweep]\ndesign = \"{design}\"\n");
                for (offset, suffix, levels) in vars {
                    s.push_str(&format!(
                        "[[sweep.variable]]\npath = \"@{}{suffix}\"\n{levels}\n",
                        base.index(1 << 16) + offset
                    ));
                }
                if let Some((q, lim, x, p)) = spec {
                    s.push_str(&format!("[sweep.specification]\nquantity = \"{q}\"\n"));
                    match lim {
                        "" => {}
                        "below+above" => s.push_str(&format!("below = {x}\nabove = {x}\n")),
                        l => s.push_str(&format!("{l} = {x}\n")),
                    }
                    s.push_str(&format!("required_probability = {p}\n"));
                }
                s
            }),
        // A sea state with harmonics and an irregular spectrum.
        (n(), n(), n(), n()).prop_map(|(a, p, pk, c)| format!(
            "\n[sea]\n[[sea.roll]]\namplitude_deg = {a}\nperiod_s = {p}\n[sea.irregular]\npeak_period_s = {pk}\ncomponents = {c}\n"
        )),
    ]
}

/// One edit of a config's text.
#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the k-th number of the text.
    Number(Index, String),
    /// Replace the value of the k-th `key = value` line.
    Value(Index, String),
    DeleteLine(Index),
    DuplicateLine(Index),
    /// Move a line elsewhere (into another section).
    MoveLine(Index, Index),
    /// Insert `key = value` before a line.
    InsertKey(Index, Key, String),
    /// Cut the text at a byte (the char boundary at or before it).
    Truncate(Index),
    /// Swap two sections (a header and the lines below it).
    SwapSections(Index, Index),
    /// Insert arbitrary text at a byte.
    Unicode(Index, String),
    /// Append a section (see [`appended_section`]).
    Append(String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        6 => (any::<Index>(), number()).prop_map(|(i, n)| Mutation::Number(i, n)),
        4 => (any::<Index>(), value()).prop_map(|(i, v)| Mutation::Value(i, v)),
        2 => any::<Index>().prop_map(Mutation::DeleteLine),
        1 => any::<Index>().prop_map(Mutation::DuplicateLine),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::MoveLine(a, b)),
        2 => (any::<Index>(), key(), value()).prop_map(|(i, k, v)| Mutation::InsertKey(i, k, v)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::SwapSections(a, b)),
        1 => (any::<Index>(), "\\PC{1,8}|[\\[\\]=\"{},.\\n#]{1,4}")
            .prop_map(|(i, s)| Mutation::Unicode(i, s)),
        3 => appended_section().prop_map(Mutation::Append),
    ]
}

/// A fuzz case: which shipped config, its edits, and command-line overrides.
#[derive(Debug, Clone)]
struct Case {
    config: Index,
    mutations: Vec<Mutation>,
    runs: Option<usize>,
    seed: Option<u64>,
}

fn case() -> impl Strategy<Value = Case> {
    (
        any::<Index>(),
        prop::collection::vec(mutation(), 1..5),
        prop::option::weighted(
            0.1,
            prop::sample::select(vec![
                0usize,
                1,
                7,
                u32::MAX as usize,
                u32::MAX as usize + 1,
                usize::MAX,
            ]),
        ),
        prop::option::weighted(0.05, any::<u64>()),
    )
        .prop_map(|(config, mutations, runs, seed)| Case {
            config,
            mutations,
            runs,
            seed,
        })
}

// ---------------------------------------------------------------------------------------------
// Applying mutations

/// Byte ranges of the numbers in `text` (a digit run not inside a word, with its sign).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let word_before = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if b[i].is_ascii_digit() && !word_before {
            let start = if i > 0 && (b[i - 1] == b'-' || b[i - 1] == b'+') {
                i - 1
            } else {
                i
            };
            let mut j = i;
            while j < b.len()
                && (b[j].is_ascii_digit()
                    || matches!(b[j], b'.' | b'_' | b'e' | b'E' | b'+' | b'-'))
            {
                j += 1;
            }
            out.push((start, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn floor_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Replaces `@k` in a path or parameter list by the file's k-th numeric path.
fn resolve_paths(section: &str, paths: &[String]) -> String {
    if paths.is_empty() {
        return section.to_string();
    }
    let mut out = String::new();
    let mut rest = section;
    while let Some(at) = rest.find("\"@") {
        out.push_str(&rest[..at + 1]);
        let tail = &rest[at + 2..];
        let digits = tail.chars().take_while(char::is_ascii_digit).count();
        let k: usize = tail[..digits].parse().unwrap_or(0);
        out.push_str(&paths[k % paths.len()]);
        rest = &tail[digits..];
    }
    out.push_str(rest);
    out
}

fn apply(text: &str, m: &Mutation, paths: &[String]) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let join = |v: Vec<&str>| {
        let mut s = v.join("\n");
        s.push('\n');
        s
    };
    match m {
        Mutation::Number(i, to) => {
            let nums = numbers(text);
            if nums.is_empty() {
                return text.to_string();
            }
            let (a, b) = nums[i.index(nums.len())];
            format!("{}{to}{}", &text[..a], &text[b..])
        }
        Mutation::Value(i, to) => {
            let kv: Vec<usize> = (0..lines.len())
                .filter(|&k| {
                    let t = lines[k].trim_start();
                    !t.starts_with('#') && !t.starts_with('[') && t.contains('=')
                })
                .collect();
            if kv.is_empty() {
                return text.to_string();
            }
            let k = kv[i.index(kv.len())];
            let (key, _) = lines[k].split_once('=').unwrap();
            let new = format!("{key}= {to}");
            let mut v = lines.clone();
            v[k] = &new;
            join(v)
        }
        Mutation::DeleteLine(i) if !lines.is_empty() => {
            let mut v = lines.clone();
            v.remove(i.index(lines.len()));
            join(v)
        }
        Mutation::DuplicateLine(i) if !lines.is_empty() => {
            let mut v = lines.clone();
            let k = i.index(lines.len());
            v.insert(k, lines[k]);
            join(v)
        }
        Mutation::MoveLine(a, b) if !lines.is_empty() => {
            let mut v = lines.clone();
            let l = v.remove(a.index(lines.len()));
            v.insert(b.index(v.len() + 1), l);
            join(v)
        }
        Mutation::InsertKey(i, k, val) => {
            let new = format!("{} = {val}", k.name());
            let mut v = lines.clone();
            v.insert(i.index(lines.len() + 1), &new);
            join(v)
        }
        Mutation::Truncate(i) => text[..floor_boundary(text, i.index(text.len() + 1))].to_string(),
        Mutation::SwapSections(a, b) => {
            // Section 0 is the preamble before the first header.
            let mut sections: Vec<Vec<&str>> = vec![Vec::new()];
            for l in &lines {
                if l.trim_start().starts_with('[') {
                    sections.push(Vec::new());
                }
                sections.last_mut().unwrap().push(l);
            }
            let n = sections.len();
            sections.swap(a.index(n), b.index(n));
            join(sections.concat())
        }
        Mutation::Unicode(i, s) => {
            let at = floor_boundary(text, i.index(text.len() + 1));
            format!("{}{s}{}", &text[..at], &text[at..])
        }
        Mutation::Append(section) => format!("{text}{}", resolve_paths(section, paths)),
        _ => text.to_string(),
    }
}

// ---------------------------------------------------------------------------------------------
// The property

/// What a config error must say: something, and the file's name.
fn assert_names_file(e: &gyromc::config::ConfigError, file: &Path, text: &str) {
    let msg = e.to_string();
    let name = file.display().to_string();
    // An error about a key a design file wrote names that design (configs/designs/…).
    let designs = file.parent().unwrap_or(Path::new("")).join("designs/");
    let designs = designs.display().to_string();
    let named = |n: &str| msg.starts_with(n) && msg.len() > n.len() + 2;
    assert!(
        named(&name) || named(&designs),
        "error does not name the file {name}: {msg:?}\n--- config ---\n{text}"
    );
    if let Some(key) = e.key() {
        assert!(!key.is_empty(), "error names an empty key: {msg}\n{text}");
    }
}

/// Loads `text` as `gyromc check` and `gyromc run` do, and what `check` prints of it. Returns
/// the outcome: 0 a study, 1 a sweep, 2 a TOML syntax error, 3 another config error.
fn load_checked(text: &str, file: &Path, overrides: &Overrides) -> usize {
    let outcome = sweep::parse(text, file, overrides, REGISTRY);
    let k = match &outcome {
        Ok(Loaded::Study(_)) => 0,
        Ok(Loaded::Sweep(_)) => 1,
        Err(gyromc::config::ConfigError::Syntax { .. }) => 2,
        Err(_) => 3,
    };
    match outcome {
        Err(e) => assert_names_file(&e, file, text),
        Ok(Loaded::Study(s)) => {
            let p = app::describe(&s);
            assert!(p.stdout.contains("is valid"), "{}", p.stdout);
            assert!(s.memory_estimate_bytes() >= 0.0);
            serde_json::to_string(&s).expect("the manifest's resolved config serialises");
        }
        Ok(Loaded::Sweep(d)) => {
            assert!(!d.cells.is_empty() && d.cells.len() == d.studies.len());
            let p = app::describe_sweep(&d);
            assert!(p.stdout.contains("cells"), "{}", p.stdout);
            serde_json::to_string(&d.sweep).unwrap();
        }
    }
    // `run` and `bench` of a plain study read it with `study::parse_study`.
    if let Err(e) = parse_study(text, file, overrides) {
        assert_names_file(&e, file, text);
    }
    k
}

fn config() -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_CASES);
    Config {
        cases,
        rng_seed: if std::env::var_os("PROPTEST_RNG_SEED").is_some() {
            Config::default().rng_seed
        } else {
            RngSeed::Fixed(DEFAULT_SEED)
        },
        failure_persistence: None,
        ..Config::default()
    }
}

#[test]
fn fuzz_loader_mutated_shipped_configs_never_panic() {
    let config = config();
    let cases = config.cases;
    let mut runner = TestRunner::new(config);
    let counts = std::cell::RefCell::new([0usize; 4]);
    let slowest = std::cell::RefCell::new((0.0, String::new()));
    let started = std::time::Instant::now();
    let trace = std::env::var_os("GYROMC_FUZZ_TRACE").map(PathBuf::from);
    let result = runner.run(&case(), |c| {
        let shipped = &corpus()[c.config.index(corpus().len())];
        let mut text = shipped.text.clone();
        for m in &c.mutations {
            text = apply(&text, m, &shipped.numeric_paths);
        }
        // The shipped path itself: a design a config names is found relative to it.
        let file = Path::new(&shipped.name).to_path_buf();
        let overrides = Overrides {
            runs: c.runs,
            seed: c.seed,
        };
        if let Some(trace) = &trace {
            // An abort (allocation failure) or a hang cannot be caught: leave the case behind.
            let _ = std::fs::write(
                trace,
                format!("# {} overrides {overrides:?}\n{text}", shipped.name),
            );
        }
        let t0 = std::time::Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| load_checked(&text, &file, &overrides)));
        let dt = t0.elapsed().as_secs_f64();
        let mut slow = slowest.borrow_mut();
        if dt > slow.0 {
            *slow = (dt, format!("{} (overrides {overrides:?})", shipped.name));
        }
        drop(slow);
        match outcome {
            Ok(k) => counts.borrow_mut()[k] += 1,
            Err(_) => {
                return Err(TestCaseError::fail(format!(
                    "the loader panicked on a mutation of {} (overrides {overrides:?}):\n{text}",
                    shipped.name
                )))
            }
        }
        Ok(())
    });
    let [study, sweep, syntax, invalid] = *counts.borrow();
    eprintln!(
        "fuzz_loader: {cases} cases in {:.1} s (with shrinking, if any): {study} loaded studies, {sweep} loaded sweeps, {syntax} TOML syntax errors, {invalid} other config errors",
        started.elapsed().as_secs_f64()
    );
    let (dt, which) = &*slowest.borrow();
    eprintln!("fuzz_loader: slowest case {dt:.3} s, a mutation of {which}");
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn fuzz_loader_every_shipped_config_loads_through_the_fuzzed_path() {
    for c in corpus() {
        let file = Path::new(&c.name);
        sweep::parse(&c.text, file, &Overrides::default(), REGISTRY)
            .unwrap_or_else(|e| panic!("{e}"));
        load_checked(&c.text, file, &Overrides::default());
    }
}

// ---------------------------------------------------------------------------------------------
// Regression tests: one per panic the fuzzing found.

/// A small valid study: a sampled pendulosity and a plain-number spin momentum.
const BASE: &str = r#"
[study]
name = "fuzz_regression"
runs = 4
seed = 1
duration_h = 1.0
step_s = 5.0
output_interval_s = 60.0

[compass]
variant = "horizontal_damping"
spin_momentum_n_m_s = 5.0
pendulosity_n_m = { nominal = 0.15, tol_pct = 2.0 }
horizontal_damping_n_m_s = 96.0
alpha0_deg = { dist = "normal", mean = 0.0, std = 0.5 }

[vessel]
start_latitude_deg = 45.0

[[vessel.legs]]
course_deg = 0.0
speed_kn = 10.0
duration_h = 1.0
"#;

/// Loads `BASE` + `extra` as `gyromc check` does; the config error (asserting that it is one,
/// not a panic, and that it names the file and `key`).
fn check_error(extra: &str, overrides: &Overrides, key: &str) -> String {
    let text = format!("{BASE}{extra}");
    let file = Path::new("fuzz/regression.toml");
    let r = catch_unwind(AssertUnwindSafe(|| {
        sweep::parse(&text, file, overrides, REGISTRY)
    }));
    let e = match r {
        Err(_) => panic!("the loader panicked on:\n{text}"),
        Ok(Ok(_)) => panic!("accepted:\n{text}"),
        Ok(Err(e)) => e,
    };
    assert_names_file(&e, file, &text);
    assert_eq!(e.key(), Some(key), "{e}");
    e.to_string()
}

#[test]
fn fuzz_regression_the_base_study_loads() {
    sweep::parse(BASE, Path::new("b.toml"), &Overrides::default(), REGISTRY).unwrap();
}

/// Found by the fuzzing: `count = 4294967296` allocated 32 GB of levels (an allocation abort,
/// exit 134) before anything was checked.
#[test]
fn fuzz_regression_a_sweep_range_of_4294967296_levels_is_a_config_error() {
    let e = check_error(
        "[sweep]\n[[sweep.variable]]\npath = \"compass.spin_momentum_n_m_s\"\nfrom = 1.0\nto = 9.0\ncount = 4294967296\n",
        &Overrides::default(),
        "sweep.variable[0].count",
    );
    assert!(e.contains("at most 10000 levels"), "{e}");
    // Levels a few at a time, but too many cells in all (100 × 100 × 100).
    let mut sweep = String::from("[sweep]\n");
    for p in [
        "compass.spin_momentum_n_m_s",
        "compass.horizontal_damping_n_m_s",
        "vessel.start_latitude_deg",
    ] {
        sweep.push_str(&format!(
            "[[sweep.variable]]\npath = \"{p}\"\nfrom = 1.0\nto = 9.0\ncount = 100\n"
        ));
    }
    let e = check_error(&sweep, &Overrides::default(), "sweep.variable");
    assert!(e.contains("at most 10000 cells, got 1000000"), "{e}");
}

/// Found by reading the range code while writing the fuzzing: `from = -1e308, to = 1e308`
/// made infinite levels, which the cells then silently left as written.
#[test]
fn fuzz_regression_a_sweep_range_that_overflows_is_a_config_error() {
    let e = check_error(
        "[sweep]\n[[sweep.variable]]\npath = \"compass.spin_momentum_n_m_s\"\nfrom = -1e308\nto = 1e308\ncount = 3\n",
        &Overrides::default(),
        "sweep.variable[0].to",
    );
    assert!(e.contains("overflows"), "{e}");
}

/// Found by the fuzzing: two widths of one parameter written as a plain number
/// (`x.std`, then `x.tol_pct`) each name a value of the file alone, but once the first has
/// turned `x` into a normal distribution the second does not, and building the cells
/// panicked ("paths were checked when read").
#[test]
fn fuzz_regression_two_widths_of_one_plain_number_swept_together_are_a_config_error() {
    let e = check_error(
        "[sweep]\n[[sweep.variable]]\npath = \"compass.spin_momentum_n_m_s.std\"\nlevels = [0.1]\n[[sweep.variable]]\npath = \"compass.spin_momentum_n_m_s.tol_pct\"\nlevels = [1.0]\n",
        &Overrides::default(),
        "sweep.variable[1].path",
    );
    assert!(e.contains("conflicts"), "{e}");
    // Either alone is a sweep.
    for w in ["std", "tol_pct"] {
        let text = format!("{BASE}[sweep]\n[[sweep.variable]]\npath = \"compass.spin_momentum_n_m_s.{w}\"\nlevels = [0.1, 0.2]\n");
        match sweep::parse(&text, Path::new("ok.toml"), &Overrides::default(), REGISTRY) {
            Ok(Loaded::Sweep(d)) => assert_eq!(d.cells.len(), 2),
            other => panic!("{w}: {other:?}"),
        }
    }
}
