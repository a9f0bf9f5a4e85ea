//! Prints the tracker's evaluation tables in markdown (see docs/motion.md):
//! 1. synthetic ground truth (`wakey-synth` families): key point error in px;
//! 2. real driving GIFs: silhouette reconstruction IoU against the baselines.
//!
//! cargo run --release -p wakey-motion --example eval [-- DATA_DIR [NAME ...]]
//!
//! NAMEs keep only the driving GIFs whose file names contain one of them; with any
//! NAME the synthetic table is skipped.

use std::path::{Path, PathBuf};
use std::time::Instant;

use wakey_core::Point;
use wakey_motion::eval::{best_affine, centroid_shift, point_error, silhouette_iou, warp_mask_affine};
use wakey_motion::{
    decode_gif, foreground_mask, initial_keypoints, DecodeLimits, DecodedGif, Frame, KeypointTracks, Tracker,
    TrackerParams,
};

/// The rim share of the extra column (the opt-in placement, docs/motion.md); `RIM=0.3`
/// in the environment picks another.
const RIM: f64 = 0.85;

fn rim_share() -> f64 {
    std::env::var("RIM").ok().and_then(|v| v.parse().ok()).unwrap_or(RIM)
}

fn main() {
    let data = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"));
    let only: Vec<String> = std::env::args().skip(2).collect();
    if only.is_empty() {
        synthetic();
    }
    real(&data, &only);
}

fn synthetic() {
    println!("### Synthetic ground truth (256×256, 24 frames, the 8 truth points tracked)\n");
    println!("| family | mean px | p95 px | max px | mean conf | jumps | hidden |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let (mut sm, mut sp) = (0.0, 0.0);
    for name in wakey_synth::FAMILIES {
        let s = wakey_synth::family(name).expect("family");
        let gif = DecodedGif {
            width: s.width,
            height: s.height,
            frames: s.frames.iter().map(|f| Frame { rgba: f.rgba.clone(), delay_ms: f.delay_ms }).collect(),
        };
        let init: Vec<Point> = s.truth[0].iter().map(|&(x, y)| Point::new(x, y)).collect();
        let (t, rep) = Tracker::default().track_points(&gif, &init).expect("track");
        let (mean, p95) = point_error(&t.frames, &s.truth, Some(&s.visible));
        let max = t
            .frames
            .iter()
            .zip(&s.truth)
            .zip(&s.visible)
            .flat_map(|((a, b), v)| {
                a.iter().zip(b).zip(v).filter(|x| *x.1).map(|((p, q), _)| (p.x - q.0).hypot(p.y - q.1))
            })
            .fold(0.0, f64::max);
        let hidden = s.visible.iter().flatten().filter(|&&v| !v).count();
        let conf = t.confidence.as_deref().map_or(0.0, mean_of);
        let jumps = rep.jumps.iter().flatten().filter(|&&j| j).count();
        println!("| {name} | {mean:.2} | {p95:.2} | {max:.2} | {conf:.2} | {jumps} | {hidden} |");
        sm += mean;
        sp += p95;
    }
    let k = wakey_synth::FAMILIES.len() as f64;
    println!("| **mean** | {:.2} | {:.2} | | | | |\n", sm / k, sp / k);
}

fn mean_of(c: &[Vec<f32>]) -> f64 {
    c.iter().flatten().map(|&v| f64::from(v)).sum::<f64>() / c.iter().map(Vec::len).sum::<usize>().max(1) as f64
}

fn real(data: &Path, only: &[String]) {
    let mut names: Vec<PathBuf> = std::fs::read_dir(data.join("driving"))
        .expect("driving folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "gif"))
        .filter(|p| only.is_empty() || only.iter().any(|o| p.to_string_lossy().contains(o.as_str())))
        .collect();
    names.sort();
    println!("### Real GIFs: silhouette reconstruction IoU (mean over frames, frame 1 included)\n");
    let rim_at = rim_share();
    println!("| gif | frames | no motion | centroid | best affine | FOMM | ours | ours, tracking only (no silhouette fit) | ours, key points at rim {rim_at} | ms/frame |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut sums = [0.0; 6];
    let (mut total_ms, mut total_frames) = (0.0, 0usize);
    for p in &names {
        let gif = decode_gif(&std::fs::read(p).expect("read"), &DecodeLimits::default()).expect("decode");
        let masks: Vec<_> = (0..gif.frames.len()).map(|f| foreground_mask(&gif, f, None).expect("mask")).collect();
        let t0 = Instant::now();
        let (tracks, _) = Tracker::default().track_with_report(&gif).expect("track");
        let ms = t0.elapsed().as_secs_f64() * 1000.0;
        let ours = silhouette_iou(&masks, &tracks, 2.0);
        // The same key points tracked without the final silhouette fit.
        let init = initial_keypoints(&gif, &TrackerParams::default()).expect("key points");
        let (plain, _) = Tracker::default().track_points(&gif, &init).expect("track");
        let glob = silhouette_iou(&masks, &plain, 2.0).mean;
        // The opt-in placement towards the rim (`TrackerParams::rim`).
        let rim = Tracker::new(TrackerParams { rim: rim_at, ..TrackerParams::default() });
        let rim = silhouette_iou(&masks, &rim.track_with_report(&gif).expect("track").0, 2.0).mean;
        let nf = masks.len() as f64;
        let cen =
            masks.iter().map(|m| warp_mask_affine(&masks[0], &centroid_shift(&masks[0], m)).iou(m)).sum::<f64>() / nf;
        let aff = masks.iter().map(|m| best_affine(&masks[0], m).1).sum::<f64>() / nf;
        let stem = p.file_stem().expect("stem").to_string_lossy().to_string();
        let fomm = std::fs::read_to_string(data.join("reference").join(format!("{stem}.fomm-driving-keypoints.json")))
            .ok()
            .and_then(|t| KeypointTracks::from_json(&t, Some((256, 256))).ok())
            .map(|t| format!("{:.3}", silhouette_iou(&masks, &t, 2.0).mean))
            .unwrap_or_else(|| "–".into());
        let n = gif.frames.len();
        println!(
            "| {stem} | {n} | {:.3} | {cen:.3} | {aff:.3} | {fomm} | {:.3} | {glob:.3} | {rim:.3} | {:.1} |",
            ours.no_motion_mean,
            ours.mean,
            ms / n as f64
        );
        for (s, v) in sums.iter_mut().zip([ours.no_motion_mean, cen, aff, ours.mean, glob, rim]) {
            *s += v;
        }
        total_ms += ms;
        total_frames += n;
    }
    let k = names.len() as f64;
    println!(
        "| **mean** | {total_frames} | {:.3} | {:.3} | {:.3} | | {:.3} | {:.3} | {:.3} | {:.1} |",
        sums[0] / k,
        sums[1] / k,
        sums[2] / k,
        sums[3] / k,
        sums[4] / k,
        sums[5] / k,
        total_ms / total_frames as f64
    );
}
