//! `cargo xtask`: project automation. Run `cargo xtask help` for the list of tasks.

mod fuzz;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("help") => print_help(),
        Some("fuzz") => std::process::exit(fuzz::run(&args[1..])),
        Some(other) => {
            eprintln!("error: unknown task {other:?}\n");
            print_help();
            std::process::exit(1);
        }
    }
}

fn print_help() {
    println!(
        "cargo xtask <task>\n\ntasks:\n  help    this list\n  fuzz    run the reader fuzz targets: fuzz --seconds T [--engine auto|libfuzzer|replay] [--json]"
    );
}
