//! `cargo xtask fuzz --seconds T [--engine auto|libfuzzer|replay] [--json]`: runs the reader
//! fuzz targets in `fuzz/` for a bounded time.
//!
//! Engines:
//! - `libfuzzer`: `cargo fuzz run TARGET` per target, with `RUSTC_BOOTSTRAP=1` so that the
//!   stable toolchain accepts cargo-fuzz's nightly flags (sanitizer instrumentation). Needs
//!   `cargo install cargo-fuzz` and a C++ compiler. libFuzzer first runs every input of
//!   `fuzz/regressions/TARGET`, `fuzz/seeds/TARGET` and `fuzz/corpus/TARGET` (the growing
//!   corpus, not in git), then mutates; crashes land in `fuzz/artifacts/TARGET/`.
//! - `replay`: the `replay` binary of `fuzz/` without libFuzzer: the same inputs, then
//!   fixed-seed random and mutated bytes. Runs anywhere.
//! - `auto` (default): `libfuzzer` when `cargo fuzz` is installed, else `replay`.
//!
//! `--json` adds the JSON reader's target (the `json` feature of strata-fuzz, which needs
//! `strata_io::parse_contours_json`).

use std::path::{Path, PathBuf};
use std::process::Command;

/// Targets that always run; `json` joins them with `--json`.
const TARGETS: [&str; 1] = ["rtstruct"];
/// libFuzzer's limit per input before it reports a timeout, in seconds.
const PER_INPUT_TIMEOUT_SECONDS: u32 = 10;
/// libFuzzer's memory limit; a reader that needs more on a small input has a bug.
const RSS_LIMIT_MB: u32 = 2048;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Engine {
    Auto,
    LibFuzzer,
    Replay,
}

/// Runs the task with the arguments after `fuzz`. Returns the process exit code.
pub fn run(args: &[String]) -> i32 {
    let mut seconds: u64 = 60;
    let mut engine = Engine::Auto;
    let mut json = false;
    let mut args = args.iter();
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--seconds" => match args.next().and_then(|s| s.parse().ok()) {
                Some(s) => seconds = s,
                None => return usage("--seconds needs a whole number"),
            },
            "--engine" => {
                engine = match args.next().map(String::as_str) {
                    Some("auto") => Engine::Auto,
                    Some("libfuzzer") => Engine::LibFuzzer,
                    Some("replay") => Engine::Replay,
                    _ => return usage("--engine is auto, libfuzzer or replay"),
                }
            }
            "--json" => json = true,
            other => return usage(&format!("unknown argument {other:?}")),
        }
    }
    let fuzz_dir = repository_root().join("fuzz");
    if engine == Engine::Auto {
        engine = if cargo_fuzz_installed() {
            Engine::LibFuzzer
        } else {
            println!(
                "cargo-fuzz is not installed (cargo install cargo-fuzz): using the replay engine"
            );
            Engine::Replay
        };
    }
    let mut targets: Vec<&str> = TARGETS.to_vec();
    if json {
        targets.push("json");
    }
    match engine {
        Engine::LibFuzzer => run_libfuzzer(&fuzz_dir, &targets, seconds, json),
        _ => run_replay(&fuzz_dir, seconds, json),
    }
}

fn usage(problem: &str) -> i32 {
    eprintln!(
        "error: {problem}\nusage: cargo xtask fuzz [--seconds T] [--engine auto|libfuzzer|replay] [--json]"
    );
    2
}

fn repository_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_owned)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn cargo_fuzz_installed() -> bool {
    Command::new("cargo")
        .args(["fuzz", "--version"])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn run_libfuzzer(fuzz_dir: &Path, targets: &[&str], seconds: u64, json: bool) -> i32 {
    let per_target = (seconds / targets.len() as u64).max(1);
    for target in targets {
        let corpus = fuzz_dir.join("corpus").join(target);
        if let Err(e) = std::fs::create_dir_all(&corpus) {
            eprintln!("error: cannot create {}: {e}", corpus.display());
            return 2;
        }
        let mut command = Command::new("cargo");
        command
            .current_dir(fuzz_dir.parent().unwrap_or(fuzz_dir))
            .env("RUSTC_BOOTSTRAP", "1")
            .args(["fuzz", "run", target]);
        if json {
            command.args(["--features", "json"]);
        }
        command.arg(&corpus);
        for extra in ["seeds", "regressions"] {
            let dir = fuzz_dir.join(extra).join(target);
            if dir.is_dir() {
                command.arg(dir);
            }
        }
        command.args([
            "--".to_owned(),
            format!("-max_total_time={per_target}"),
            format!("-timeout={PER_INPUT_TIMEOUT_SECONDS}"),
            format!("-rss_limit_mb={RSS_LIMIT_MB}"),
        ]);
        println!("fuzz {target} with libFuzzer for {per_target} s");
        match command.status() {
            Ok(status) if status.success() => {}
            Ok(status) => {
                eprintln!(
                    "fuzz {target}: libFuzzer stopped with {status}; the input is in {}. Add it to fuzz/regressions/{target}/ with a test.",
                    fuzz_dir.join("artifacts").join(target).display()
                );
                return 1;
            }
            Err(e) => {
                eprintln!("error: cannot run cargo fuzz: {e}");
                return 2;
            }
        }
    }
    0
}

fn run_replay(fuzz_dir: &Path, seconds: u64, json: bool) -> i32 {
    let manifest = fuzz_dir.join("Cargo.toml");
    let mut command = Command::new("cargo");
    command
        .args(["run", "--release", "--manifest-path"])
        .arg(&manifest)
        .args(["--no-default-features", "--bin", "replay"]);
    if json {
        command.args(["--features", "json"]);
    }
    command.args(["--", &seconds.to_string()]);
    match command.status() {
        Ok(status) if status.success() => 0,
        Ok(_) => 1,
        Err(e) => {
            eprintln!("error: cannot run the replay harness: {e}");
            2
        }
    }
}
