//! One parameter schema, every surface: the CLI's flags, the HTTP API's `settings`, and
//! the wasm options each accept every parameter of `wakey::PARAMS`, and ten random
//! settings give byte-identical project JSON through all three. The output parameters
//! (the schema's `Output` group: timing, palettes, presets, ...) are not part of a project;
//! ten random sets of them give byte-identical files through `wakey render` and the HTTP
//! API's export.
//!
//! The server runs as `wakey serve --port 0` and is spoken to over plain HTTP/1.1 on
//! loopback; the wasm options go through `wakey_wasm::engine`, the code behind the JS API.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};

use serde_json::{json, Map, Value};
use wakey::settings::{Group, Kind};
use wakey::{Format, PARAMS};

fn sample_gif() -> Vec<u8> {
    wakey::sample::gif().unwrap()
}

/// A small deterministic generator (SplitMix64), so failures reproduce.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn pick<T: Clone>(&mut self, xs: &[T]) -> T {
        xs[(self.next() % xs.len() as u64) as usize].clone()
    }
}

/// A random valid value for `name`: within its slider (or a sensible part of its range),
/// rounded to two decimals so that every surface reads the same number; sometimes its
/// "off" value.
fn random_value(rng: &mut Rng, p: &wakey::Param, gif_bg: [u8; 3]) -> Value {
    let round = |x: f64| (x * 100.0).round() / 100.0;
    if let Some(off) = p.off {
        if rng.unit() < 0.15 && !matches!(p.kind, Kind::Color) {
            return serde_json::from_str(off).unwrap();
        }
    }
    match p.kind {
        Kind::Float { min, max } => {
            let (lo, hi) = match (p.name, p.slider) {
                ("size", _) => (24.0, 120.0),
                ("letter_spacing", _) => (-4.0, 10.0),
                ("line_height", _) => (0.8, 2.0),
                ("margin", _) => (0.0, 40.0),
                ("max_glyph_offset", _) => (0.02, 0.3),
                ("max_glyph_turn", _) => (2.0, 30.0),
                ("densify", _) => (0.01, 0.3),
                (_, Some(s)) => (s.min.max(min), s.max.min(max)),
                _ => (min, max.min(min + 10.0)),
            };
            json!(round(lo + (hi - lo) * rng.unit()).clamp(min, max))
        }
        Kind::Int { min, max } => {
            let (lo, hi) = match p.name {
                "keypoints" => (4, 14),
                "neighbors" => (1, 12),
                _ => (min, max),
            };
            json!(lo + rng.next() % (hi - lo + 1))
        }
        Kind::Bool => json!(rng.unit() < 0.5),
        Kind::Auto => rng.pick(&[Value::Null, json!(true), json!(false)]),
        Kind::Choice(c) => json!(rng.pick(c)),
        Kind::Color if p.name == "background" => {
            json!(rng.pick(&["white", "transparent", "#fafafa", "rgb(250,240,230)"]))
        }
        Kind::Color => json!(rng.pick(&["tomato", "#123456", "navy", "rgb(10,120,30)"])),
        Kind::OptionalRgb => rng.pick(&[Value::Null, json!(gif_bg)]),
        Kind::Range => rng.pick(&[json!("1.."), json!("..3"), json!("0..=2"), json!("1..4")]),
    }
}

/// Random output settings that `format` takes. `compose` (the server keeps no GIF to
/// compose with) and `crf` (MP4 and WebM, ffmpeg's own tests) are left at their defaults.
fn random_output(rng: &mut Rng, format: &str, run: usize) -> Map<String, Value> {
    let vector = ["svg", "svg-css", "lottie", "tgs"].contains(&format);
    let mut m = Map::new();
    for p in PARAMS.iter().filter(|p| p.group == Group::Output) {
        let v = match p.name {
            "compose" | "crf" => continue,
            "quality" if format != "webp" => continue,
            "quality" => rng.pick(&[json!(60), json!(85.5)]),
            "interpolate" if !vector => continue,
            "preset" if format != "tgs" => continue,
            "preset" => json!("telegram"),
            "interpolate" => json!(run.is_multiple_of(2)),
            "speed" => rng.pick(&[json!(0.5), json!(1.25), json!(2)]),
            "fps" => rng.pick(&[Value::Null, json!(10), json!(24.5)]),
            "loop" => json!(rng.next() % 4),
            "compose_gap" => json!(rng.next() % 20),
            "matte" => rng.pick(&[Value::Null, json!("#202124"), json!("white")]),
            _ => random_value(rng, p, [0, 0, 0]),
        };
        m.insert(p.name.to_string(), v);
    }
    m
}

/// `name=value&...` as the export query takes it (the command line's spelling).
fn query(flat: &Map<String, Value>) -> String {
    let enc = |s: &str| -> String {
        s.bytes()
            .map(|b| {
                if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                    (b as char).to_string()
                } else {
                    format!("%{b:02X}")
                }
            })
            .collect()
    };
    flat.iter()
        .map(|(k, v)| {
            let v = match v {
                Value::Null => "none".to_string(),
                Value::String(s) => s.clone(),
                v => v.to_string(),
            };
            format!("{k}={}", enc(&v))
        })
        .collect::<Vec<_>>()
        .join("&")
}

/// The CLI flags for a flat settings object.
fn cli_args(settings: &Map<String, Value>) -> Vec<String> {
    let mut args = Vec::new();
    for (name, v) in settings {
        let p = wakey::settings::param(name).unwrap();
        match (p.kind, v) {
            (Kind::Bool, Value::Bool(b)) => {
                let default = p.default_value() == Value::Bool(true);
                if *b != default {
                    args.push(if default { format!("--no-{}", p.name.replace('_', "-")) } else { p.flag() });
                }
            }
            (Kind::Auto, v) => {
                args.push(p.flag());
                args.push(match v {
                    Value::Bool(true) => "yes".into(),
                    Value::Bool(false) => "no".into(),
                    _ => "auto".into(),
                });
            }
            (_, Value::Null) => {}
            (Kind::OptionalRgb, Value::Array(c)) => {
                args.push(p.flag());
                args.push(format!("rgb({},{},{})", c[0], c[1], c[2]));
            }
            (_, Value::String(s)) => {
                args.push(p.flag());
                args.push(s.clone());
            }
            (_, v) => {
                args.push(p.flag());
                args.push(v.to_string());
            }
        }
    }
    args
}

struct Server {
    child: Child,
    port: u16,
    _dir: tempfile::TempDir,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start_server() -> Server {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_wakey"))
        .args(["serve", "--port", "0", "--workers", "1", "--data-dir"])
        .arg(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let port: u16 =
        line.trim().trim_end_matches('/').rsplit(':').next().unwrap().parse().unwrap_or_else(|_| panic!("{line}"));
    Server { child, port, _dir: dir }
}

/// One HTTP/1.1 request on loopback: (status, body).
fn http(port: u16, method: &str, path: &str, body: &[u8]) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let head = format!(
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    s.write_all(head.as_bytes()).unwrap();
    s.write_all(body).unwrap();
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).unwrap();
    let split = raw.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
    let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
    let status: u16 = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    let mut body = raw[split + 4..].to_vec();
    if head.contains("transfer-encoding: chunked") {
        let mut out = Vec::new();
        let mut rest = &body[..];
        loop {
            let nl = rest.windows(2).position(|w| w == b"\r\n").unwrap();
            let n = usize::from_str_radix(std::str::from_utf8(&rest[..nl]).unwrap().trim(), 16).unwrap();
            if n == 0 {
                break;
            }
            out.extend_from_slice(&rest[nl + 2..nl + 2 + n]);
            rest = &rest[nl + 4 + n..];
        }
        body = out;
    }
    (status, body)
}

fn json_of(body: &[u8]) -> Value {
    serde_json::from_slice(body).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(body)))
}

#[test]
fn every_surface_takes_every_parameter_and_agrees_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let gif_bytes = sample_gif();
    let gif_path = dir.path().join("sample.gif");
    std::fs::write(&gif_path, &gif_bytes).unwrap();
    let gif = wakey::Limits::default().decode_gif(&gif_bytes).unwrap();
    let f0 = &gif.frames[0];
    let gif_bg = wakey::motion::estimate_background(&f0.rgba, gif.width, gif.height);

    let server = start_server();
    let (st, up) = http(server.port, "POST", "/api/uploads?name=sample.gif", &gif_bytes);
    assert_eq!(st, 201, "{}", String::from_utf8_lossy(&up));
    let gif_id = json_of(&up)["id"].as_str().unwrap().to_string();
    // The schema the web app reads is the library's.
    let (st, schema) = http(server.port, "GET", "/api/params", b"");
    assert_eq!(st, 200);
    assert_eq!(json_of(&schema), wakey::settings::schema_json());

    let mut rng = Rng(17);
    let mut changed = std::collections::BTreeSet::new();
    for run in 0..10 {
        let mut flat = Map::new();
        for p in PARAMS.iter().filter(|p| p.group != Group::Output) {
            let v = random_value(&mut rng, p, gif_bg);
            if v != p.default_value() {
                changed.insert(p.name);
            }
            flat.insert(p.name.to_string(), v);
        }
        let text = rng.pick(&["Hi", "Wakey", "ok\nGo"]);

        // CLI.
        let out = dir.path().join(format!("run{run}.json"));
        let o = Command::new(env!("CARGO_BIN_EXE_wakey"))
            .args(["animate", "--quiet", "--gif"])
            .arg(&gif_path)
            .args(["--text", &text.replace('\n', "\\n"), "-o"])
            .arg(&out)
            .args(cli_args(&flat))
            .output()
            .unwrap();
        assert!(o.status.success(), "run {run}: {}\n{flat:?}", String::from_utf8_lossy(&o.stderr));
        let cli = std::fs::read(&out).unwrap();

        // HTTP API.
        let req = json!({"gif": gif_id, "text": {"text": text}, "settings": flat});
        let (st, created) = http(server.port, "POST", "/api/projects", req.to_string().as_bytes());
        assert_eq!(st, 201, "run {run}: {}", String::from_utf8_lossy(&created));
        let id = json_of(&created)["id"].as_i64().unwrap();
        let (st, api) = http(server.port, "GET", &format!("/api/projects/{id}/export?format=json"), b"");
        assert_eq!(st, 200);

        // wasm options (camelCase names, as JS passes them).
        let mut opts = Map::new();
        opts.insert("text".into(), json!(text));
        for (k, v) in &flat {
            opts.insert(wakey::settings::param(k).unwrap().camel(), v.clone());
        }
        let o = wakey_wasm::engine::Options::from_json(&Value::Object(opts).to_string()).unwrap();
        let tracks = wakey_wasm::engine::track(&gif, &o).unwrap();
        let p = wakey_wasm::engine::animate(&gif, &tracks, &o, None, Some("sample.gif".into())).unwrap();
        let wasm = wakey_wasm::engine::encode(&p, Format::Json).unwrap();

        let show = |b: &[u8]| String::from_utf8_lossy(&b[..b.len().min(600)]).into_owned();
        assert!(cli == api, "run {run}: CLI and HTTP API differ\n{}\n{}", show(&cli), show(&api));
        assert!(cli == wasm, "run {run}: CLI and wasm differ\n{}\n{}", show(&cli), show(&wasm));
        // And the settings are the ones asked for.
        let back = wakey::Project::from_json(std::str::from_utf8(&cli).unwrap()).unwrap().settings();
        let mut want = wakey::Settings::from_json(&Value::Object(flat.clone())).unwrap();
        want.text.text = text.into();
        assert_eq!(back, want, "run {run}");

        // Output settings: `wakey render` and the HTTP API's export write the same bytes.
        // Every format in turn, so that each output parameter meets one that takes it.
        let format = ["gif", "webp", "svg", "apng", "tgs", "lottie", "frames", "svg-css"][run % 8];
        let out_flat = random_output(&mut rng, format, run);
        for (k, v) in &out_flat {
            if *v != wakey::settings::param(k).unwrap().default_value() {
                changed.insert(wakey::settings::param(k).unwrap().name);
            }
        }
        let file = dir.path().join(format!("run{run}.out"));
        let o = Command::new(env!("CARGO_BIN_EXE_wakey"))
            .args(["render", "--quiet"])
            .arg(&out)
            .args(["--format", format, "-o"])
            .arg(&file)
            .args(cli_args(&out_flat))
            .output()
            .unwrap();
        assert!(o.status.success(), "run {run} ({format}): {}\n{out_flat:?}", String::from_utf8_lossy(&o.stderr));
        let rendered = std::fs::read(&file).unwrap();
        let path = format!("/api/projects/{id}/export?format={format}&{}", query(&out_flat));
        let (st, exported) = http(server.port, "GET", &path, b"");
        assert_eq!(st, 200, "run {run} {path}: {}", String::from_utf8_lossy(&exported));
        assert!(rendered == exported, "run {run}: wakey render and the HTTP export differ ({format}, {out_flat:?})");
        // The settings were applied: the same file as the facade's export with them.
        let want_out = wakey::Settings::from_json(&Value::Object(out_flat.clone())).unwrap().output;
        let project = wakey::Project::from_json(std::str::from_utf8(&cli).unwrap()).unwrap();
        let fmt = want_out.format(Format::from_name(format).unwrap()).unwrap();
        let direct = wakey::export_output(&project, fmt, &want_out, None).unwrap().bytes;
        assert!(rendered == direct, "run {run}: the output settings were not all applied ({format})");
    }
    // Every parameter took a non-default value in some run.
    let missed: Vec<_> =
        PARAMS.iter().map(|p| p.name).filter(|n| !changed.contains(n) && !["compose", "crf"].contains(n)).collect();
    assert!(missed.is_empty(), "never varied: {missed:?}");
    let _ = Path::new("");
}
