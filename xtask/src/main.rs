//! `cargo xtask`: project automation. Run `cargo xtask help` for the list of tasks.

fn main() {
    let task = std::env::args().nth(1);
    match task.as_deref() {
        None | Some("help") => print_help(),
        Some(other) => {
            eprintln!("error: unknown task {other:?}\n");
            print_help();
            std::process::exit(1);
        }
    }
}

fn print_help() {
    println!("cargo xtask <task>\n\ntasks:\n  help    this list");
}
