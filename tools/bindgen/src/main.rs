//! `wakey-bindgen --target web|nodejs --out-dir DIR MODULE.wasm`: writes the JS glue and the
//! TypeScript types for a module built from `crates/wasm`, as `wasm-bindgen` (the
//! wasm-bindgen-cli program) does with its default options.
//!
//! Judgement call: the same library the `wasm-bindgen` program is built on
//! (wasm-bindgen-cli-support), compiled as a member of this workspace. `cargo install
//! wasm-bindgen-cli` compiles a second copy of shared dependencies plus an HTTP client,
//! server and TLS stack for its test runner, and took 12 minutes of a fresh machine's test
//! run; this compiles within the workspace build. scripts/build-wasm.sh runs it.

use std::path::PathBuf;
use std::process::ExitCode;

use wasm_bindgen_cli_support::Bindgen;

const USAGE: &str = "usage: wakey-bindgen --target web|nodejs --out-dir DIR MODULE.wasm";

struct Args {
    target: String,
    out_dir: PathBuf,
    input: PathBuf,
}

fn parse(mut args: impl Iterator<Item = String>) -> Result<Args, String> {
    let (mut target, mut out_dir, mut input) = (None, None, None);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--target" => target = Some(args.next().ok_or("--target needs a value")?),
            "--out-dir" => out_dir = Some(PathBuf::from(args.next().ok_or("--out-dir needs a value")?)),
            "-h" | "--help" => return Err(USAGE.into()),
            s if s.starts_with('-') => return Err(format!("unknown option {s}\n{USAGE}")),
            _ if input.is_some() => return Err(format!("one module at a time\n{USAGE}")),
            _ => input = Some(PathBuf::from(a)),
        }
    }
    Ok(Args { target: target.ok_or(USAGE)?, out_dir: out_dir.ok_or(USAGE)?, input: input.ok_or(USAGE)? })
}

fn run(a: &Args) -> Result<(), String> {
    let mut b = Bindgen::new();
    // The library's errors are anyhow's; `{:#}` prints their causes too.
    fn e(e: impl std::fmt::Display) -> String {
        format!("{e:#}")
    }
    match a.target.as_str() {
        "web" => b.web(true).map_err(e)?,
        "nodejs" => b.nodejs(true).map_err(e)?,
        t => return Err(format!("unknown --target {t}: web or nodejs")),
    };
    // The wasm-bindgen program's defaults: TypeScript types, and the module's default path
    // in the glue (so `init()` finds `<name>_bg.wasm` beside the script).
    b.input_path(&a.input).typescript(true).omit_default_module_path(false);
    b.generate(&a.out_dir).map_err(e)
}

fn main() -> ExitCode {
    match parse(std::env::args().skip(1)).and_then(|a| run(&a)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(m) => {
            eprintln!("wakey-bindgen: {m}");
            ExitCode::from(2)
        }
    }
}
