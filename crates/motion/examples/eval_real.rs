//! Silhouette reconstruction IoU and tracking speed on the real driving GIFs.
//!
//! cargo run --release -p wakey-motion --example eval_real [-- DATA_DIR [PNG_OUT_DIR]]
//! With PNG_OUT_DIR, writes frames with the key points drawn (for eyeballing).

use std::path::{Path, PathBuf};
use std::time::Instant;

use wakey_motion::eval::silhouette_iou;
use wakey_motion::{decode_gif, foreground_mask, DecodeLimits, DecodedGif, KeypointSource, KeypointTracks, Tracker};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let data = args
        .get(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"));
    let png_out = args.get(2).map(PathBuf::from);
    let mut names: Vec<PathBuf> = std::fs::read_dir(data.join("driving"))
        .expect("driving folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "gif"))
        .collect();
    names.sort();
    println!(
        "{:<22} {:>6} {:>9} {:>9} {:>9} {:>9} {:>8}",
        "gif", "frames", "no-motion", "tracker", "fomm", "conf", "ms/frame"
    );
    let (mut s_none, mut s_trk, mut total_ms, mut total_frames) = (0.0, 0.0, 0.0, 0usize);
    for p in &names {
        let gif = decode_gif(&std::fs::read(p).unwrap(), &DecodeLimits::default()).unwrap();
        let masks: Vec<_> = (0..gif.frames.len()).map(|f| foreground_mask(&gif, f, None).unwrap()).collect();
        let t0 = Instant::now();
        let tracks = Tracker::default().keypoints(&gif).unwrap();
        let ms = t0.elapsed().as_secs_f64() * 1000.0;
        let r = silhouette_iou(&masks, &tracks, 2.0);
        let stem = p.file_stem().unwrap().to_string_lossy().to_string();
        let fomm = std::fs::read_to_string(data.join("reference").join(format!("{stem}.fomm-driving-keypoints.json")))
            .ok()
            .and_then(|t| KeypointTracks::from_json(&t, Some((256, 256))).ok())
            .map(|t| format!("{:.3}", silhouette_iou(&masks, &t, 2.0).mean))
            .unwrap_or_else(|| "-".into());
        let conf = tracks.confidence.as_ref().map_or(0.0, |c| {
            c.iter().flatten().map(|&v| f64::from(v)).sum::<f64>() / c.iter().map(Vec::len).sum::<usize>() as f64
        });
        let n = gif.frames.len();
        println!(
            "{stem:<22} {n:>6} {:>9.3} {:>9.3} {fomm:>9} {conf:>9.2} {:>8.2}",
            r.no_motion_mean,
            r.mean,
            ms / n as f64
        );
        s_none += r.no_motion_mean;
        s_trk += r.mean;
        total_ms += ms;
        total_frames += n;
        if let Some(dir) = &png_out {
            write_overlays(dir, &stem, &gif, &tracks, &masks);
        }
    }
    let k = names.len() as f64;
    println!(
        "{:<22} {:>6} {:>9.3} {:>9.3} {:>9} {:>9} {:>8.2}",
        "MEAN",
        total_frames,
        s_none / k,
        s_trk / k,
        "",
        "",
        total_ms / total_frames as f64
    );
}

fn write_overlays(dir: &Path, stem: &str, gif: &DecodedGif, tracks: &KeypointTracks, masks: &[wakey_motion::Mask]) {
    std::fs::create_dir_all(dir).unwrap();
    let colours: [[u8; 3]; 10] = [
        [230, 25, 75],
        [60, 180, 75],
        [0, 130, 200],
        [245, 130, 48],
        [145, 30, 180],
        [70, 240, 240],
        [240, 50, 230],
        [210, 245, 60],
        [128, 0, 0],
        [0, 0, 128],
    ];
    let step = (gif.frames.len() / 6).max(1);
    for f in (0..gif.frames.len()).step_by(step) {
        let mut rgba = gif.frames[f].rgba.clone();
        // Tint the background (outside the mask) blue so the mask shows.
        for (px, &m) in rgba.chunks_exact_mut(4).zip(&masks[f].data) {
            if !m {
                px[0] /= 2;
                px[1] /= 2;
                px[3] = 255;
            }
        }
        for (i, p) in tracks.frames[f].iter().enumerate() {
            let c = colours[i % 10];
            for dy in -2i64..=2 {
                for dx in -2i64..=2 {
                    let (x, y) = (p.x.round() as i64 + dx, p.y.round() as i64 + dy);
                    if x >= 0 && y >= 0 && x < i64::from(gif.width) && y < i64::from(gif.height) {
                        let o = ((y * i64::from(gif.width) + x) * 4) as usize;
                        rgba[o..o + 4].copy_from_slice(&[c[0], c[1], c[2], 255]);
                    }
                }
            }
        }
        let file = std::fs::File::create(dir.join(format!("{stem}-{f:03}.png"))).unwrap();
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), gif.width, gif.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.write_header().unwrap().write_image_data(&rgba).unwrap();
    }
}
