//! `cargo xtask`: project automation. Run `cargo xtask help` for the list of tasks.

mod accuracy;
mod bench;
mod docs;
mod fixtures;
mod fuzz;
mod heap;
mod shape;
mod test;
mod torture;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Counts live and peak heap bytes for `cargo xtask bench`, only while asked to.
#[global_allocator]
pub(crate) static HEAP: heap::CountingHeap = heap::CountingHeap;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    match args.as_slice() {
        [] | ["help"] => {
            print_help();
            ExitCode::SUCCESS
        }
        ["fixtures"] => match fixtures::write(&fixtures_dir()) {
            Ok(count) => {
                println!("wrote {count} files below {}", fixtures_dir().display());
                ExitCode::SUCCESS
            }
            Err(error) => {
                eprintln!("error: cannot write the fixtures: {error}");
                ExitCode::FAILURE
            }
        },
        ["docs"] => match docs::write(&repo_root()) {
            Ok(paths) => {
                for path in &paths {
                    println!("wrote {}", path.display());
                }
                ExitCode::SUCCESS
            }
            Err(error) => {
                eprintln!("error: cannot make the README pictures: {error}");
                ExitCode::FAILURE
            }
        },
        ["docs", "--check"] => match docs::stale(&repo_root()) {
            Ok(stale) if stale.is_empty() => {
                println!("README pictures are up to date");
                ExitCode::SUCCESS
            }
            Ok(stale) => {
                for path in &stale {
                    eprintln!("stale: {}", path.display());
                }
                eprintln!("run `cargo xtask docs` to regenerate them");
                ExitCode::FAILURE
            }
            Err(error) => {
                eprintln!("error: cannot make the README pictures: {error}");
                ExitCode::FAILURE
            }
        },
        ["fuzz", rest @ ..] => {
            let rest: Vec<String> = rest.iter().map(|s| s.to_string()).collect();
            match fuzz::run(&rest) {
                0 => ExitCode::SUCCESS,
                code => ExitCode::from(u8::try_from(code).unwrap_or(1)),
            }
        }
        ["accuracy", rest @ ..] => {
            let rest: Vec<String> = rest.iter().map(|s| s.to_string()).collect();
            ExitCode::from(u8::try_from(accuracy::run(&rest)).unwrap_or(1))
        }
        ["bench", rest @ ..] => {
            let rest: Vec<String> = rest.iter().map(|s| s.to_string()).collect();
            ExitCode::from(u8::try_from(bench::run(&rest)).unwrap_or(1))
        }
        ["shape", rest @ ..] => {
            let rest: Vec<String> = rest.iter().map(|s| s.to_string()).collect();
            ExitCode::from(u8::try_from(shape::run(&rest)).unwrap_or(1))
        }
        ["test", rest @ ..] => {
            let rest: Vec<String> = rest.iter().map(|s| s.to_string()).collect();
            ExitCode::from(u8::try_from(test::run(&repo_root(), &rest)).unwrap_or(1))
        }
        ["torture", rest @ ..] => {
            let rest: Vec<String> = rest.iter().map(|s| s.to_string()).collect();
            ExitCode::from(u8::try_from(torture::run(&rest)).unwrap_or(1))
        }
        ["fixtures", "--check"] => {
            let stale = fixtures::stale(&fixtures_dir());
            if stale.is_empty() {
                println!("fixtures are up to date");
                ExitCode::SUCCESS
            } else {
                for path in &stale {
                    eprintln!("stale: fixtures/{}", path.display());
                }
                eprintln!("run `cargo xtask fixtures` to regenerate them");
                ExitCode::FAILURE
            }
        }
        other => {
            eprintln!("error: unknown task {other:?}\n");
            print_help();
            ExitCode::FAILURE
        }
    }
}

/// The repository's root directory.
/// The value after flag `arg` (`--cases 10`), or an error saying it needs `what`.
pub(crate) fn flag_value(
    rest: &mut std::slice::Iter<'_, String>,
    arg: &str,
    what: &str,
) -> Result<String, String> {
    rest.next()
        .cloned()
        .ok_or_else(|| format!("{arg} needs {what}"))
}

/// `text`, the value of flag `arg`, as a whole number.
pub(crate) fn whole_number<T: std::str::FromStr>(arg: &str, text: &str) -> Result<T, String> {
    text.parse()
        .map_err(|_| format!("{arg} needs a whole number, not {text:?}"))
}

pub(crate) fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The repository's `fixtures/` directory.
fn fixtures_dir() -> PathBuf {
    repo_root().join("fixtures")
}

fn print_help() {
    println!(
        "cargo xtask <task>\n\ntasks:\n  help                this list\n  accuracy [--only fixtures|families] [--family NAME] [--itk auto|off|PYTHON] [--markdown FILE] [build options]\n                      leave-one-slice-out accuracy against shape-based interpolation, nearest slice and ITK\n  shape [--seeds N] [--seed S]\n                      needles and folds of the default build on the generated families (10 seeds: 510 stacks)\n  test                the whole suite: cargo test --workspace, then the Python package's pytest suite\n                      (a virtualenv in target/python-venv; the release CLI for the byte-equality tests)\n  bench [--sizes 10k,30k,100k,300k,1M] [--threads N] [--repeat R] [--optimise] [--shapes blob,branch]\n                      whole-pipeline timings, peak heap and growth exponents on synthetic stacks\n  fixtures            regenerate fixtures/*.json and fixtures/bad/ from xtask/src/fixtures.rs\n  fixtures --check    fail if the committed fixtures differ from what the generator makes\n  docs                regenerate the README pictures in docs/images/ from xtask/src/docs.rs\n  docs --check        fail if the committed pictures differ from what the generator makes\n  fuzz --seconds T    run the fuzz targets (readers, whole pipeline) [--engine auto|libfuzzer|replay] [--target NAME]\n  torture --cases N --seed S [--size K] [--optimise] [--jobs J] [--timeout SECS] [--out DIR] [--no-shrink]\n                      the whole pipeline on generated hard stacks, failures shrunk\n  torture --replay FILE [--caps flat|tent] [--optimise]\n                      replay one stack (a shrunk failure)"
    );
}
