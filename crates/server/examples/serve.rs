//! The server without the CLI, for working on the frontend:
//! `cargo run -p wakey-server --example serve -- [port] [data-dir]`.

fn main() -> std::io::Result<()> {
    let mut args = std::env::args().skip(1);
    let port = args.next().and_then(|p| p.parse().ok()).unwrap_or(8080);
    let data_dir = args.next().unwrap_or_else(|| "wakey-data".into()).into();
    wakey_server::serve(wakey_server::Config { port, data_dir, ..Default::default() })
}
