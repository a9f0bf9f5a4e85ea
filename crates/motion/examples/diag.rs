//! Per-point, per-frame truth error and confidence for one synthetic family, and a
//! contact sheet (truth green +, tracked red ×) in the temp dir. `h` marks a hidden point.
//! MIRROR=1 flips the GIF left to right first (the tracker should not care).
//!
//! cargo run --release -p wakey-motion --example diag -- rotate
use wakey_core::Point;
use wakey_motion::{DecodedGif, Frame, Tracker};

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "rotate".into());
    let mut s = wakey_synth::family(&name).expect("family");
    if std::env::var_os("MIRROR").is_some() {
        let w = s.width as usize;
        for f in &mut s.frames {
            for row in f.rgba.chunks_mut(w * 4) {
                let px: Vec<[u8; 4]> = row.chunks(4).rev().map(|p| [p[0], p[1], p[2], p[3]]).collect();
                row.copy_from_slice(&px.concat());
            }
        }
        for t in &mut s.truth {
            for p in t.iter_mut() {
                p.0 = w as f64 - 1.0 - p.0;
            }
        }
    }
    let init: Vec<Point> = s.truth[0].iter().map(|&(x, y)| Point::new(x, y)).collect();
    // SHIFT=A pushes the character A px further left and right (it leaves the frame).
    if let Some(a) = std::env::var("SHIFT").ok().and_then(|v| v.parse::<f64>().ok()) {
        let n = s.frames.len();
        s.shift_x(|f| (a * (std::f64::consts::TAU * f as f64 / n as f64).sin()).round() as i64);
    }
    let gif = DecodedGif {
        width: s.width,
        height: s.height,
        frames: s.frames.iter().map(|f| Frame { rgba: f.rgba.clone(), delay_ms: f.delay_ms }).collect(),
    };
    let (t, rep) = Tracker::default().track_points(&gif, &init).expect("track");
    print!("frame  rot°  ");
    for n in &s.truth_names {
        print!("{:>11}", &n[..n.len().min(10)]);
    }
    println!();
    // A contact sheet: every frame, truth green, tracked red.
    let (w, h) = (s.width as usize, s.height as usize);
    let cols = 6;
    let rows = s.frames.len().div_ceil(cols);
    let mut sheet = vec![255u8; cols * w * rows * h * 4];
    for (f, fr) in s.frames.iter().enumerate() {
        let (ox, oy) = ((f % cols) * w, (f / cols) * h);
        let mut put = |x: i64, y: i64, c: [u8; 3]| {
            if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                let i = ((oy + y as usize) * cols * w + ox + x as usize) * 4;
                sheet[i..i + 4].copy_from_slice(&[c[0], c[1], c[2], 255]);
            }
        };
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) * 4;
                let px = &fr.rgba[i..i + 3];
                put(x as i64, y as i64, [px[0] / 2 + 127, px[1] / 2 + 127, px[2] / 2 + 127]);
            }
        }
        for (p, q) in t.frames[f].iter().zip(&s.truth[f]) {
            for d in -4i64..=4 {
                put(q.0 as i64 + d, q.1 as i64, [0, 160, 0]);
                put(q.0 as i64, q.1 as i64 + d, [0, 160, 0]);
                put(p.x as i64 + d, p.y as i64 + d, [220, 0, 0]);
                put(p.x as i64 + d, p.y as i64 - d, [220, 0, 0]);
            }
        }
    }
    let path = std::env::temp_dir().join(format!("diag-{name}.png"));
    let file = std::fs::File::create(&path).expect("sheet");
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), (cols * w) as u32, (rows * h) as u32);
    enc.set_color(png::ColorType::Rgba);
    enc.write_header().and_then(|mut wr| wr.write_image_data(&sheet)).expect("png");
    eprintln!("contact sheet: {}", path.display());
    for (f, (pts, tr)) in t.frames.iter().zip(&s.truth).enumerate() {
        let g = rep.global[f];
        let rot = g[2].atan2(g[0]).to_degrees();
        print!("{f:>5} {rot:>5.1}  ");
        for (k, (p, q)) in pts.iter().zip(tr).enumerate() {
            let e = (p.x - q.0).hypot(p.y - q.1);
            let c = t.confidence.as_ref().unwrap()[f][k];
            let mark = if s.visible[f][k] { ' ' } else { 'h' };
            print!("{:>5.1}{mark}/{:.2}", e, c);
        }
        println!();
    }
}
