//! The `serpens` command line. Argument parsing and exit codes only; the library does the work.
#![forbid(unsafe_code)]

fn main() {
    println!("serpens {}", env!("CARGO_PKG_VERSION"));
}
