//! Chunk integrity: every chunk file carries a CRC-32 and every shard manifest a
//! checksum of its values, verified on every read. `merge` refuses a damaged chunk naming the
//! file and the `--resume` command that recomputes it; `run --resume` recomputes it. The fault
//! injection damages chunk files and manifests at random (bit flips in the header, body and
//! end mark, zeroed spans, truncations) and requires every damaged directory to be either
//! refused with a message naming the damaged file or merged to tables identical to an
//! uninterrupted run — never exit 0 with different tables.

use crate::common::{gyromc, tmp};
use crate::shards::assert_same_tables;
use gyromc::app::{self, ConsoleText, RunOptions};
use gyromc::shard::ShardSpec;
use gyromc::study::{load_study, Overrides, Study};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The smoke study shortened to 2 h (a few ms a run), written into `dir`.
fn short_smoke(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string("configs/smoke.toml").unwrap();
    let text = text
        .replacen("duration_h = 12.0", "duration_h = 2.0", 1)
        .replacen("settling_window_h = 2.0", "settling_window_h = 0.5", 1);
    let p = dir.join("short_smoke.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn load(config: &Path, runs: usize) -> Study {
    load_study(
        config,
        &Overrides {
            runs: Some(runs),
            seed: None,
        },
    )
    .unwrap()
}

/// `gyromc run` in this process (threads 2, quiet).
fn run(study: &mut Study, out: &Path, shard: Option<ShardSpec>, resume: bool) -> (u8, String) {
    let stop = AtomicBool::new(false);
    let opts = RunOptions {
        threads: 2,
        force: false,
        shard,
        resume,
        top_up: false,
        keep_chunks: false,
        stop: &stop,
        resume_command: String::new(),
        verify_step: None,
        junit: None,
    };
    let mut text = ConsoleText::default();
    let result = app::run(study, out, &opts, None, &|| {}, &mut text);
    if let Err(e) = &result {
        text.err(e.message());
    }
    (app::exit_code(&result), text.stderr)
}

/// `gyromc merge DIR` in this process: its exit code and stderr.
fn merge(out: &Path) -> (u8, String) {
    let mut text = ConsoleText::default();
    let result = app::merge(out, None, false, None, &mut text);
    if let Err(e) = &result {
        text.err(e.message());
    }
    (app::exit_code(&result), text.stderr)
}

fn chunk_files(shard: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(shard)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "bin"))
        .collect();
    v.sort();
    v
}

/// Flips bit `bit` of byte `at`.
fn flip(path: &Path, at: usize, bit: u8) {
    let mut b = std::fs::read(path).unwrap();
    b[at] ^= 1 << bit;
    std::fs::write(path, b).unwrap();
}

/// Reproducer: one bit flipped in the middle of a chunk file, then `gyromc merge`, exited 0
/// with `stats`/`stats_ci` different from an uninterrupted run; `run --resume` kept the chunk
/// ("5 of 5 chunks kept").
#[test]
fn a_flipped_bit_in_a_chunk_is_refused_by_merge_and_recomputed_by_resume() {
    let dir = tmp("integrity_flip");
    let config = short_smoke(&dir);
    let mut study = load(&config, 40);
    let whole = dir.join("whole");
    assert_eq!(run(&mut study, &whole, None, false).0, 0);

    // merge: refused, naming the chunk and the command that recomputes it.
    let out = dir.join("sharded");
    for i in 0..2 {
        let spec = ShardSpec { index: i, count: 2 };
        assert_eq!(run(&mut study, &out, Some(spec), false).0, 0);
    }
    let chunks = chunk_files(&out.join("shards/shard-1-of-2"));
    let victim = &chunks[1];
    let len = std::fs::metadata(victim).unwrap().len() as usize;
    flip(victim, len / 2, 3);
    let o = gyromc(&["merge", s(&out)]);
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_ne!(o.status.code(), Some(0), "{e}");
    assert!(
        e.contains(s(victim)) && e.contains("checksum") && e.contains("--shard 1/2 --resume"),
        "{e}"
    );
    assert!(!out.join("manifest.json").exists());
    // The printed command recomputes the chunk (and only it); then the merge is the whole run.
    let cmd = e.split('`').nth(1).expect("a quoted command");
    let words: Vec<&str> = cmd.split(' ').collect();
    assert!(words[0].ends_with("gyromc"), "{cmd}");
    let o = gyromc(&words[1..]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("(3 chunks, 2 kept from before)"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = gyromc(&["merge", s(&out)]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_same_tables(&whole, &out);

    // run --resume of a whole study: the damaged chunk is run again, the others kept.
    let out = dir.join("resumed");
    assert_eq!(run(&mut study, &out, Some(ShardSpec::WHOLE), false).0, 0);
    let chunks = chunk_files(&out.join("shards/shard-0-of-1"));
    assert_eq!(chunks.len(), 5);
    // 64 bytes zeroed at offset 4000, the second reproducer.
    let mut b = std::fs::read(&chunks[2]).unwrap();
    b[4000..4064].fill(0);
    std::fs::write(&chunks[2], b).unwrap();
    let (o, e) = run(&mut study, &out, None, true);
    assert_eq!(o, 0, "{e}");
    assert!(e.contains("4 of 5 chunks kept, 1 run"), "{e}");
    assert_same_tables(&whole, &out);
}

/// The position classes damage is injected into.
#[derive(Debug, Clone, Copy)]
enum Damage {
    /// A bit of the first 64 bytes (magic, config hash, seed, run range).
    HeaderBit,
    /// A bit between the header and the end mark.
    BodyBit,
    /// A bit of the last 12 bytes (end mark and checksum).
    EndBit,
    /// 1 to 64 bytes zeroed anywhere.
    ZeroSpan,
    /// Cut at a random length.
    Truncate,
    /// Random bytes appended.
    Append,
}

const DAMAGE: [Damage; 6] = [
    Damage::HeaderBit,
    Damage::BodyBit,
    Damage::EndBit,
    Damage::ZeroSpan,
    Damage::Truncate,
    Damage::Append,
];

/// `bytes` damaged as `how` (always changed).
fn damage(bytes: &[u8], how: Damage, rng: &mut impl Rng) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let n = b.len();
    let bit = |b: &mut Vec<u8>, at: usize, rng: &mut dyn rand::RngCore| {
        b[at] ^= 1 << rng.random_range(0..8);
    };
    match how {
        Damage::HeaderBit => bit(&mut b, rng.random_range(0..64.min(n)), rng),
        Damage::BodyBit => bit(&mut b, rng.random_range(64..n - 12), rng),
        Damage::EndBit => bit(&mut b, rng.random_range(n - 12..n), rng),
        Damage::ZeroSpan => {
            let len = rng.random_range(1..=64);
            let at = rng.random_range(0..n - len);
            if b[at..at + len].iter().all(|x| *x == 0) {
                b[at] = 1;
            } else {
                b[at..at + len].fill(0);
            }
        }
        Damage::Truncate => b.truncate(rng.random_range(0..n)),
        Damage::Append => b.extend((0..rng.random_range(1..16)).map(|_| rng.random::<u8>())),
    }
    b
}

/// ≥ 200 trials: one chunk file or shard manifest of a finished two-shard study damaged at
/// random; `merge` must refuse naming the file, or give the uninterrupted run's tables. Every
/// 20th trial also resumes the damaged shard and merges: the tables must then be the
/// uninterrupted run's.
#[test]
fn random_damage_to_chunks_and_manifests_is_refused_or_resumed_never_merged_silently() {
    let dir = tmp("integrity_faults");
    let config = short_smoke(&dir);
    let mut study = load(&config, 32);
    let whole = dir.join("whole");
    assert_eq!(run(&mut study, &whole, None, false).0, 0);
    let out = dir.join("sharded");
    let specs = [0, 1].map(|index| ShardSpec { index, count: 2 });
    for spec in specs {
        assert_eq!(run(&mut study, &out, Some(spec), false).0, 0);
    }
    // Every file a merge reads: 2 chunks and a manifest per shard.
    let mut targets: Vec<(ShardSpec, PathBuf)> = Vec::new();
    for spec in specs {
        let shard = out.join("shards").join(spec.dir_name());
        targets.extend(chunk_files(&shard).into_iter().map(|p| (spec, p)));
        targets.push((spec, shard.join("manifest.json")));
    }
    assert_eq!(targets.len(), 6);
    let pristine: Vec<Vec<u8>> = targets
        .iter()
        .map(|(_, p)| std::fs::read(p).unwrap())
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(22);
    let (mut refused, mut merged, mut resumed) = (0, 0, 0);
    let trials = 216;
    let started = std::time::Instant::now();
    for trial in 0..trials {
        let t = trial % targets.len();
        let how = DAMAGE[(trial / targets.len()) % DAMAGE.len()];
        let (spec, path) = &targets[t];
        let damaged = damage(&pristine[t], how, &mut rng);
        std::fs::write(path, &damaged).unwrap();
        let what = format!("trial {trial}: {how:?} of {}", path.display());
        let (o, stderr) = merge(&out);
        if o == 0 {
            // Accepted: only if the damage did not change what the study's tables say.
            assert_same_tables(&whole, &out);
            merged += 1;
        } else {
            assert!(stderr.contains(s(path)), "{what}: {stderr}");
            refused += 1;
        }
        if trial % 20 == 0 {
            let (o, e) = run(&mut study, &out, Some(*spec), true);
            assert_eq!(o, 0, "{what}: resume: {e}");
            let (o, stderr) = merge(&out);
            assert_eq!(o, 0, "{what}: merge after resume: {stderr}");
            assert_same_tables(&whole, &out);
            resumed += 1;
        }
        std::fs::write(path, &pristine[t]).unwrap();
    }
    assert!(refused + merged == trials && resumed >= 10);
    // Nearly every damage is refused; the checksums leave nothing of a chunk's bytes unchecked.
    assert!(refused >= trials - 10, "{refused} refused, {merged} merged");
    eprintln!(
        "{trials} trials: {refused} refused, {merged} merged, {resumed} resumed, in {:.1} s",
        started.elapsed().as_secs_f64()
    );
}
