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
mod serve;
mod shapes_cmd;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = commands::Cli::parse();
    // Rust ignores SIGPIPE, so `println!` into a closed pipe panics; take the default
    // action (end quietly) like every other Unix filter. Not for the server.
    #[cfg(unix)]
    if cli.is_filter() {
        // SAFETY: before any thread exists; SIG_DFL is a valid handler.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        }
    }
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(limits::exit_code(&e))
        }
    }
}
