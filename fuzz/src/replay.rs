//! The fuzz targets without libFuzzer: replays every regression and seed input, then feeds
//! random and mutated bytes (a fixed-seed xorshift generator, so a run is reproducible) to each
//! target until the time is up. A panic ends the run (exit 1) with the offending input saved
//! under `fuzz/artifacts/<target>/`.
//!
//! `cargo run --release --no-default-features --bin replay -- SECONDS [TARGET...]`

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Largest random input, in bytes.
const MAX_RANDOM_LEN: usize = 4096;
/// Most byte edits applied to one seed.
const MAX_EDITS: u64 = 8;
/// An input that takes longer than this is a finding (readers handle kilobytes in
/// microseconds): it is saved as `slow-*` and fails the run.
const SLOW_INPUT: Duration = Duration::from_secs(1);

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

fn mutate(seed: &[u8], rng: &mut XorShift) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for _ in 0..1 + rng.next() % MAX_EDITS {
        if bytes.is_empty() {
            bytes.push(rng.next() as u8);
            continue;
        }
        let i = rng.below(bytes.len());
        let byte = rng.next() as u8;
        match rng.next() % 6 {
            0 => bytes[i] = byte,
            1 => bytes[i] ^= 1 << (byte % 8),
            2 => bytes.insert(i, byte),
            3 => {
                bytes.remove(i);
            }
            // Overwrite four bytes with an extreme length, where DICOM keeps its lengths.
            4 => {
                let value = [u32::MAX, 0xFFFF_FFFE, 0x7FFF_FFFF, 0][rng.below(4)];
                for (k, b) in value.to_le_bytes().into_iter().enumerate() {
                    if let Some(slot) = bytes.get_mut(i + k) {
                        *slot = b;
                    }
                }
            }
            _ => bytes.truncate(i),
        }
    }
    bytes
}

/// Runs one input; returns false when it was slow (and saved).
fn run_one(target: &str, run: fn(&[u8]), input: &[u8]) -> bool {
    let start = Instant::now();
    let outcome = std::panic::catch_unwind(|| run(input));
    let elapsed = start.elapsed();
    if let Err(payload) = outcome {
        let saved = save(target, "crash", input);
        let message = payload
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_owned()))
            .unwrap_or_default();
        eprintln!(
            "{target}: PANIC on the input saved as {} ({} bytes): {message}",
            saved.display(),
            input.len()
        );
        std::process::exit(1);
    }
    if elapsed > SLOW_INPUT {
        let saved = save(target, "slow", input);
        eprintln!(
            "{target}: {:.1} s on the input saved as {}",
            elapsed.as_secs_f64(),
            saved.display()
        );
        return false;
    }
    true
}

fn save(target: &str, kind: &str, input: &[u8]) -> PathBuf {
    let artifacts = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("artifacts")
        .join(target);
    let saved = artifacts.join(format!("{kind}-{:016x}", fingerprint(input)));
    let _ = std::fs::create_dir_all(&artifacts);
    let _ = std::fs::write(&saved, input);
    saved
}

/// FNV-1a of the input, to name a saved crash.
fn fingerprint(input: &[u8]) -> u64 {
    input.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn main() {
    let seconds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let chosen: Vec<String> = std::env::args().skip(2).collect();
    let targets: Vec<strata_fuzz::Target> = strata_fuzz::targets()
        .into_iter()
        .filter(|(name, _)| chosen.is_empty() || chosen.iter().any(|c| c == name))
        .collect();
    if targets.is_empty() {
        eprintln!("no such target: {chosen:?}");
        std::process::exit(2);
    }
    strata_tests::case::capture_panics();
    let budget = Duration::from_secs(seconds) / targets.len().max(1) as u32;
    let mut slow_inputs = 0usize;
    for (target, run) in targets {
        let mut seeds = Vec::new();
        for dir in ["regressions", "seeds", "corpus"] {
            for file in files_in(&root.join(dir).join(target)) {
                if let Ok(bytes) = std::fs::read(&file) {
                    slow_inputs += usize::from(!run_one(target, run, &bytes));
                    seeds.push(bytes);
                }
            }
        }
        let replayed = seeds.len();
        if seeds.is_empty() {
            seeds.push(Vec::new());
        }
        let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
        let start = Instant::now();
        let mut executions: u64 = 0;
        let mut slowest = Duration::ZERO;
        while start.elapsed() < budget {
            let input = if rng.next().is_multiple_of(4) {
                let len = rng.below(MAX_RANDOM_LEN);
                (0..len).map(|_| rng.next() as u8).collect()
            } else {
                let seed = &seeds[rng.below(seeds.len())];
                mutate(seed, &mut rng)
            };
            let t = Instant::now();
            slow_inputs += usize::from(!run_one(target, run, &input));
            slowest = slowest.max(t.elapsed());
            executions += 1;
        }
        println!(
            "{target}: replayed {replayed} files, then {executions} random/mutated inputs in {:.1} s, no panic (slowest input {:.1} ms)",
            start.elapsed().as_secs_f64(),
            slowest.as_secs_f64() * 1e3
        );
    }
    if slow_inputs > 0 {
        eprintln!("{slow_inputs} input(s) took longer than {SLOW_INPUT:?}");
        std::process::exit(1);
    }
}
