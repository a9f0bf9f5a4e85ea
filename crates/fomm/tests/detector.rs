//! The detector as a key point source: images and GIF frames in, pixels out; errors.

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor};
use wakey_core::{KeypointTracks, Rect};
use wakey_fomm::{
    normalize_kp, source_pixels, text_motion, Config, FommDetector, KpDetector, NormalizeOptions, SourceRaster,
};
use wakey_motion::{DecodedGif, Frame, KeypointSource};

fn tiny() -> Config {
    Config { block_expansion: 4, max_features: 32, ..Config::mgif256() }
}

/// Zero weights, identity BatchNorm; the kp conv's centre tap looks at the input's
/// own channels (the hourglass concatenates them last), so every heatmap peaks on the
/// darkest spot. The Jacobian conv is FOMM's initialisation: zero weights, identity bias.
fn dark_spot_detector() -> KpDetector {
    KpDetector::from_tensors(tiny(), dark_spot_tensors()).unwrap()
}

fn dark_spot_tensors() -> HashMap<String, Tensor> {
    let c = tiny();
    let dev = Device::Cpu;
    let mut t: HashMap<String, Tensor> = HashMap::new();
    for (name, shape) in c.tensor_shapes() {
        let v = if name.ends_with("running_var") || name.ends_with("norm.weight") {
            Tensor::ones(shape.as_slice(), DType::F32, &dev).unwrap()
        } else {
            Tensor::zeros(shape.as_slice(), DType::F32, &dev).unwrap()
        };
        t.insert(name, v);
    }
    let f = c.out_filters();
    let mut kp = vec![0f32; c.num_kp * f * 49];
    for k in 0..c.num_kp {
        for ch in c.block_expansion..f {
            kp[(k * f + ch) * 49 + 3 * 7 + 3] = -4.0;
        }
    }
    t.insert("kp.weight".into(), Tensor::from_vec(kp, (c.num_kp, f, 7, 7), &dev).unwrap());
    t.insert("jacobian.bias".into(), Tensor::new(&[1f32, 0., 0., 1.], &dev).unwrap());
    t.remove("down.weight"); // built from FOMM's rule when absent
    t
}

/// Where the dark-spot detector reports a spot at `u` (continuous pixels) on an image
/// axis of `len` pixels. Its centre tap makes heatmap cell j look at 256-px pixel
/// 4(j+3) (centre +½), while FOMM's grid spreads the 58 cells over the whole image, as
/// a trained detector expects: so a hand-made detector reads slightly compressed.
fn reported(u: f64, len: u32) -> f64 {
    let j = (u * 256.0 / f64::from(len) - 12.5) / 4.0;
    let v = 2.0 * j / 57.0 - 1.0;
    ((v + 1.0) / 2.0 * 255.0 + 0.5) * f64::from(len) / 256.0
}

/// White `w × h` RGBA with a black disc of radius `r` at (cx, cy).
fn disc(w: u32, h: u32, cx: f64, cy: f64, r: f64) -> Vec<u8> {
    let mut px = vec![255u8; (w * h * 4) as usize];
    for y in 0..h {
        for x in 0..w {
            let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            if dx * dx + dy * dy <= r * r {
                let i = ((y * w + x) * 4) as usize;
                px[i..i + 3].copy_from_slice(&[0, 0, 0]);
            }
        }
    }
    px
}

#[test]
fn key_points_land_on_the_spot_in_image_pixels() {
    let det = FommDetector::new(dark_spot_detector());
    // A wide, non-square image: the mapping back must undo the anisotropic resize.
    let (w, h) = (400u32, 180u32);
    for (cx, cy) in [(130.0, 70.0), (260.0, 110.0)] {
        let kp = det.detect_rgba(&disc(w, h, cx, cy, 14.0), w, h).unwrap();
        assert_eq!(kp.value.len(), 10);
        let px = source_pixels(&kp, SourceRaster { width: w, height: h, text_box: Rect::new(0., 0., 1., 1.) });
        let (ex, ey) = (reported(cx, w), reported(cy, h));
        for p in &px {
            assert!((p.x - ex).abs() < 1.5 && (p.y - ey).abs() < 1.5, "({}, {}) vs ({ex}, {ey})", p.x, p.y);
        }
        // FOMM's Jacobian initialisation gives the identity for any heatmap.
        for j in kp.jacobian.unwrap() {
            for (a, b) in j.iter().flatten().zip([1.0, 0.0, 0.0, 1.0]) {
                assert!((a - b).abs() < 1e-5);
            }
        }
    }
    // Transparent pixels count as white: a transparent "black" disc is not found, an
    // opaque one is.
    let mut rgba = disc(w, h, 300.0, 60.0, 14.0);
    let opaque = disc(w, h, 100.0, 120.0, 14.0);
    for (i, p) in rgba.chunks_exact_mut(4).enumerate() {
        p[3] = if opaque[i * 4] == 0 { 255 } else { 0 };
        if opaque[i * 4] == 0 {
            p[..3].copy_from_slice(&[0, 0, 0]);
        }
    }
    let px = det.detect_rgba(&rgba, w, h).unwrap().value[0];
    let p = wakey_fomm::normalized_to_pixels(px, w, h, 256);
    assert!((p[0] - reported(100.0, w)).abs() < 1.5 && (p[1] - reported(120.0, h)).abs() < 1.5, "{p:?}");
}

#[test]
fn a_gif_becomes_tracks_that_follow_the_spot() {
    let mut det = FommDetector::new(dark_spot_detector());
    det.batch = 2; // three frames: one full batch and one partial
    let (w, h) = (160u32, 120u32);
    let centres = [(50.0, 60.0), (80.0, 55.0), (105.0, 70.0)];
    let gif = DecodedGif {
        width: w,
        height: h,
        frames: centres.iter().map(|&(x, y)| Frame { rgba: disc(w, h, x, y, 9.0), delay_ms: 80 }).collect(),
    };
    let tracks: KeypointTracks = det.keypoints(&gif).unwrap();
    tracks.validate().unwrap();
    assert_eq!((tracks.width, tracks.height, tracks.frame_count(), tracks.count()), (w, h, 3, 10));
    for (f, &(cx, cy)) in centres.iter().enumerate() {
        let p = tracks.frames[f][0];
        let (ex, ey) = (reported(cx, w), reported(cy, h));
        assert!((p.x - ex).abs() < 1.5 && (p.y - ey).abs() < 1.5, "frame {f}: {p:?} vs ({ex}, {ey})");
    }
    // The subject box is the character's, from the foreground on frame 1.
    let s = tracks.subject.expect("a subject box");
    assert!(s.x0 > 35.0 && s.x1 < 65.0, "{s:?}");
}

#[test]
fn text_motion_reproduces_normalize_kp_in_raster_pixels() {
    let det = FommDetector::new(dark_spot_detector());
    let (w, h) = (256u32, 256u32);
    let source = det.detect_rgba(&disc(w, h, 128.0, 128.0, 10.0), w, h).unwrap();
    let driving: Vec<_> = [(100.0, 100.0), (140.0, 90.0)]
        .iter()
        .map(|&(x, y)| det.detect_rgba(&disc(w, h, x, y, 10.0), w, h).unwrap())
        .collect();
    let raster = SourceRaster { width: w, height: h, text_box: Rect::new(20.0, 100.0, 236.0, 156.0) };
    let rel = text_motion(
        &source,
        raster,
        &driving,
        NormalizeOptions { adapt_movement_scale: false, ..NormalizeOptions::relative_points() },
    )
    .unwrap();
    assert_eq!(rel.subject, Some(raster.text_box));
    // Frame 1 is the source; frame 2 moved by the driving motion (+40, −10 px).
    let s = source_pixels(&source, raster)[0];
    assert!((rel.frames[0][0] - s).hypot() < 1e-9);
    let d = rel.frames[1][0] - rel.frames[0][0];
    let (ex, ey) = (reported(140.0, w) - reported(100.0, w), reported(90.0, h) - reported(100.0, h));
    assert!((d.x - ex).abs() < 1.0 && (d.y - ey).abs() < 1.0, "{d:?} vs ({ex}, {ey})");
    // Absolute mode: the driving key points themselves.
    let abs = text_motion(&source, raster, &driving, NormalizeOptions::absolute()).unwrap();
    assert!((abs.frames[0][0].x - reported(100.0, w)).abs() < 1.0);
    // normalize_kp agrees with itself through the public API.
    let n = normalize_kp(&source, &driving[1], &driving[0], NormalizeOptions::absolute()).unwrap();
    assert_eq!(n.value, driving[1].value);
}

#[test]
fn bad_weights_and_inputs_are_clear_errors() {
    for bytes in [&b""[..], b"not a safetensors file at all", &[255u8; 64]] {
        let e = FommDetector::from_safetensors(bytes).unwrap_err().to_string();
        assert!(e.contains("cannot use the FOMM weights"), "{e}");
    }
    // A valid safetensors file that is not a detector.
    let t = HashMap::from([("x".to_string(), Tensor::zeros(3, DType::F32, &Device::Cpu).unwrap())]);
    let bytes = safetensors_bytes(&t);
    let e = FommDetector::from_safetensors(&bytes).unwrap_err().to_string();
    assert!(e.contains("kp.weight"), "{e}");
    // Without a config in the metadata the mgif-256 shapes are expected: a tiny
    // state dict is refused with the tensor's name and both shapes.
    let bytes = safetensors_bytes(&dark_spot_tensors());
    let e = FommDetector::from_safetensors(&bytes).unwrap_err().to_string();
    assert!(e.contains("predictor.encoder.down_blocks.0.conv.weight") && e.contains("[64, 3, 3, 3]"), "{e}");
    // Truncated weights.
    let e = FommDetector::from_safetensors(&bytes[..bytes.len() / 2]).unwrap_err().to_string();
    assert!(e.contains("cannot use the FOMM weights"), "{e}");
    let det = FommDetector::new(dark_spot_detector());
    let e = det.detect_rgba(&[0u8; 10], 4, 4).unwrap_err().to_string();
    assert!(e.contains("needs 64 bytes"), "{e}");
    let gif = DecodedGif { width: 4, height: 4, frames: vec![] };
    assert!(det.keypoints(&gif).is_err());
}

fn safetensors_bytes(t: &HashMap<String, Tensor>) -> Vec<u8> {
    let dir = std::env::temp_dir().join(format!("wakey-fomm-test-{}.safetensors", std::process::id()));
    candle_core::safetensors::save(t, &dir).unwrap();
    let b = std::fs::read(&dir).unwrap();
    let _ = std::fs::remove_file(&dir);
    b
}
