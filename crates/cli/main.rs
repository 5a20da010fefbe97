//! The `reachline` command; everything it does lives in the library.

fn main() -> std::process::ExitCode {
    reachline::cli::main()
}
