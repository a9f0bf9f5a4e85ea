//! `wakey`: animate text by mimicking a character in a GIF.

// First: its `exit_codes!` macro is used by the others.
#[macro_use]
mod limits;
mod batch;
mod commands;
mod detector;
mod eval;
mod fonts;
mod io;
mod output;
mod shapes_cmd;
mod serve;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = commands::Cli::parse();
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(limits::exit_code(&e))
        }
    }
}
