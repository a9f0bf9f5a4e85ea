//! `wakey serve`: the authoring web app and its API in one process.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

pub const EXAMPLES: &str = "\
Examples:
  wakey serve                                   # http://127.0.0.1:8080/, data under $XDG_DATA_HOME/wakey
  wakey serve --port 0 --data-dir /tmp/wk       # any free port; the URL is the first line printed
  wakey serve --allow-origin chrome-extension://abcdefghijklmnopabcdefghijklmnop";

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Address to listen on. Keep 127.0.0.1 unless you mean to serve other machines.
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    /// Port; 0 picks a free one.
    #[arg(long, default_value_t = 8080)]
    port: u16,
    /// Folder for the database and uploads [default: $XDG_DATA_HOME/wakey or ~/.local/share/wakey].
    #[arg(long)]
    data_dir: Option<PathBuf>,
    /// Generations that run at once [default: the number of cores, at most 8].
    #[arg(long)]
    workers: Option<usize>,
    /// Generations that may wait for a worker; beyond that the answer is "busy" (HTTP 503).
    #[arg(long, default_value_t = 16)]
    queue: usize,
    /// Largest upload in MB.
    #[arg(long, default_value_t = 20)]
    max_upload_mb: usize,
    /// Largest GIF width and height in pixels (the server's --max-width and --max-height).
    #[arg(long, value_name = "PX", default_value_t = 1024, help_heading = LIMITS)]
    max_dimension: u32,
    /// Most GIF frames.
    #[arg(long, value_name = "N", default_value_t = 300, help_heading = LIMITS)]
    max_frames: usize,
    /// Most GIF pixels over all frames (width × height × frames; also what the decoder inflates).
    #[arg(long, value_name = "N", default_value_t = 150_000_000, help_heading = LIMITS)]
    max_pixels: u64,
    /// The same in millions (older spelling of --max-pixels).
    #[arg(long, hide = true, conflicts_with = "max_pixels")]
    max_megapixels: Option<u64>,
    /// Most characters of text.
    #[arg(long, visible_alias = "max-text-chars", value_name = "CHARS", default_value_t = 500, help_heading = LIMITS)]
    max_text: usize,
    /// Longest one generation (tracking, deformation) may run, in seconds.
    #[arg(long, value_name = "SECS", default_value_t = 120.0, help_heading = LIMITS)]
    timeout: f64,
    /// An origin that may call the API from elsewhere (the browser extension's); repeatable.
    #[arg(long)]
    allow_origin: Vec<String>,
    /// A host name the server also answers to besides localhost, 127.0.0.1 and [::1]
    /// (requests naming any other host are refused: DNS rebinding); repeatable.
    #[arg(long)]
    allow_host: Vec<String>,
    /// FOMM key point detector weights (safetensors): the Input view then offers FOMM key
    /// points. Needs a build with `--features fomm` (see docs/fomm.md).
    #[arg(long, value_name = "kp.safetensors")]
    fomm_weights: Option<PathBuf>,
}

const LIMITS: &str = "Limits (0 = no limit; a job past one gets HTTP 422 naming it)";

fn timeout(secs: f64) -> Result<Option<std::time::Duration>> {
    if !(secs.is_finite() && (0.0..=1e9).contains(&secs)) {
        return Err(
            crate::limits::Usage(format!("--timeout must be a number of seconds, 0 or more, not {secs}")).into()
        );
    }
    Ok((secs > 0.0).then(|| std::time::Duration::from_secs_f64(secs)))
}

fn default_data_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("XDG_DATA_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("wakey");
    }
    match std::env::var_os("HOME") {
        Some(h) => PathBuf::from(h).join(".local/share/wakey"),
        None => PathBuf::from("wakey-data"),
    }
}

pub fn serve(a: ServeArgs) -> Result<()> {
    let defaults = wakey_server::Config::default();
    let data_dir = a.data_dir.unwrap_or_else(default_data_dir);
    std::fs::create_dir_all(&data_dir)
        .with_context(|| format!("cannot create the data folder {}", data_dir.display()))?;
    let config = wakey_server::Config {
        host: a.host,
        port: a.port,
        data_dir,
        workers: a.workers.unwrap_or(defaults.workers).max(1),
        queue: a.queue,
        limits: wakey_server::Limits {
            max_upload_bytes: a.max_upload_mb.max(1) << 20,
            max_dimension: a.max_dimension,
            max_frames: a.max_frames,
            max_total_pixels: a.max_megapixels.map_or(a.max_pixels, |m| m.saturating_mul(1_000_000)),
            max_text_chars: a.max_text,
            timeout: timeout(a.timeout)?,
            ..defaults.limits
        },
        allow_origins: a.allow_origin,
        allow_hosts: a.allow_host,
        fomm_weights: a.fomm_weights,
    };
    wakey_server::serve(config).context("the server stopped")
}
