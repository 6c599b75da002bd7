//! The `grasp` binary: parses the command line and reports errors with a non-zero exit.

use clap::Parser;

fn main() {
    let cli = grasp::cli::Cli::parse();
    match grasp::cli::main_with(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    }
}
