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
    /// Largest GIF width or height in pixels.
    #[arg(long, default_value_t = 1024)]
    max_dimension: u32,
    /// Most GIF frames.
    #[arg(long, default_value_t = 300)]
    max_frames: usize,
    /// Most pixels over all frames (width × height × frames), in millions.
    #[arg(long, default_value_t = 150)]
    max_megapixels: u64,
    /// Most characters of text.
    #[arg(long, default_value_t = 500)]
    max_text_chars: usize,
    /// An origin that may call the API from elsewhere (the browser extension's); repeatable.
    #[arg(long)]
    allow_origin: Vec<String>,
    /// FOMM key point detector weights (safetensors): the Input view then offers FOMM key
    /// points. Needs a build with `--features fomm` (see docs/fomm.md).
    #[arg(long, value_name = "kp.safetensors")]
    fomm_weights: Option<PathBuf>,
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
            max_total_pixels: a.max_megapixels.saturating_mul(1_000_000),
            max_text_chars: a.max_text_chars,
            ..defaults.limits
        },
        allow_origins: a.allow_origin,
        fomm_weights: a.fomm_weights,
    };
    wakey_server::serve(config).context("the server stopped")
}
