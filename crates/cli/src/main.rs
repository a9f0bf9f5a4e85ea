//! `wakey`: animate text by mimicking a character in a GIF.
//!
//! Laid out like ripgrep: `args` (every flag), `ui` (stderr), `inputs` (files, `-`),
//! `output` (export options), `limits` (limit flags and exit codes), and `cmd`, one module
//! per command. Imports run one way: `cmd` → the others; nothing imports `cmd` but `main`.

// First: its `exit_codes!` macro is used by the others.
#[macro_use]
mod limits;
mod args;
mod cmd;
mod detector;
mod inputs;
mod output;
mod ui;

use std::process::ExitCode;

use clap::Parser;

/// `wakey --version`: the version and the build's optional features: the facade's
/// ([`wakey::FEATURES`]) and the CLI's own `serve` and `scale`.
fn long_version() -> &'static str {
    let mut features: Vec<(&str, bool)> = wakey::FEATURES.to_vec();
    features.push(("serve", cfg!(feature = "serve")));
    features.push(("scale", cfg!(feature = "scale")));
    features.sort_unstable();
    let list: Vec<String> =
        features.iter().map(|(name, on)| format!("{name} {}", if *on { "on" } else { "off" })).collect();
    Box::leak(format!("{}\nfeatures: {}", env!("CARGO_PKG_VERSION"), list.join(", ")).into_boxed_str())
}

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    // Rust ignores SIGPIPE, so `println!` into a closed pipe panics; take the default
    // action (end quietly) like every other Unix filter. Not for the server.
    #[cfg(unix)]
    if cli.is_filter() {
        // SAFETY: before any thread exists; SIG_DFL is a valid handler.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        }
    }
    match cmd::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(limits::exit_code(&e))
        }
    }
}
