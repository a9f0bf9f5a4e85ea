//! GIF decoding: compositing rules checked pixel by pixel on GIFs made here, limits,
//! damaged input, and the real driving GIFs.

use std::borrow::Cow;
use std::path::Path;

use gif::{DisposalMethod, Encoder, Repeat};
use wakey_motion::{decode_gif, DecodeLimits, MotionError};

const RED: [u8; 4] = [255, 0, 0, 255];
const GREEN: [u8; 4] = [0, 255, 0, 255];
const BLUE: [u8; 4] = [0, 0, 255, 255];
const CLEAR: [u8; 4] = [0, 0, 0, 0];

/// Global palette: 0 red, 1 green, 2 blue, 3 white.
const PALETTE: [u8; 12] = [255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255];

struct F {
    left: u16,
    top: u16,
    width: u16,
    height: u16,
    pixels: Vec<u8>,
    dispose: DisposalMethod,
    transparent: Option<u8>,
    palette: Option<Vec<u8>>,
    interlaced: bool,
    delay: u16,
}

fn f(left: u16, top: u16, width: u16, height: u16, index: u8) -> F {
    F {
        left,
        top,
        width,
        height,
        pixels: vec![index; usize::from(width) * usize::from(height)],
        dispose: DisposalMethod::Keep,
        transparent: None,
        palette: None,
        interlaced: false,
        delay: 10,
    }
}

/// Rows in GIF interlaced order: every 8th from 0, every 8th from 4, every 4th from 2,
/// every 2nd from 1.
fn interlace(pixels: &[u8], width: usize, height: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(pixels.len());
    for (start, step) in [(0, 8), (4, 8), (2, 4), (1, 2)] {
        for y in (start..height).step_by(step) {
            out.extend_from_slice(&pixels[y * width..(y + 1) * width]);
        }
    }
    out
}

fn encode(w: u16, h: u16, frames: Vec<F>) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = Encoder::new(&mut out, w, h, &PALETTE).unwrap();
        enc.set_repeat(Repeat::Infinite).unwrap();
        for fr in frames {
            let data = if fr.interlaced {
                interlace(&fr.pixels, usize::from(fr.width), usize::from(fr.height))
            } else {
                fr.pixels.clone()
            };
            let frame = gif::Frame {
                left: fr.left,
                top: fr.top,
                width: fr.width,
                height: fr.height,
                buffer: Cow::Owned(data),
                dispose: fr.dispose,
                transparent: fr.transparent,
                palette: fr.palette,
                interlaced: fr.interlaced,
                delay: fr.delay,
                ..gif::Frame::default()
            };
            enc.write_frame(&frame).unwrap();
        }
    }
    out
}

fn px(g: &wakey_motion::DecodedGif, f: usize, x: u32, y: u32) -> [u8; 4] {
    g.pixel(f, x, y).unwrap()
}

#[test]
fn disposal_keep_composites_over_previous() {
    let mut a = f(0, 0, 4, 4, 0);
    a.dispose = DisposalMethod::Keep;
    let b = f(1, 1, 2, 2, 1);
    let g = decode_gif(&encode(4, 4, vec![a, b]), &DecodeLimits::default()).unwrap();
    assert_eq!((g.width, g.height, g.frames.len()), (4, 4, 2));
    assert_eq!(px(&g, 0, 1, 1), RED);
    assert_eq!(px(&g, 1, 0, 0), RED);
    assert_eq!(px(&g, 1, 1, 1), GREEN);
    assert_eq!(px(&g, 1, 2, 2), GREEN);
    assert_eq!(px(&g, 1, 3, 3), RED);
    assert_eq!(g.frames[1].rgba.len(), 4 * 4 * 4);
}

#[test]
fn disposal_background_clears_only_the_frame_rectangle() {
    let base = f(0, 0, 4, 4, 0);
    let mut mid = f(1, 1, 2, 2, 1);
    mid.dispose = DisposalMethod::Background;
    let top = f(3, 0, 1, 1, 2);
    let g = decode_gif(&encode(4, 4, vec![base, mid, top]), &DecodeLimits::default()).unwrap();
    assert_eq!(px(&g, 1, 1, 1), GREEN);
    // Frame 3: the middle rectangle is cleared to transparent, the rest stays red.
    for (x, y) in [(1, 1), (2, 1), (1, 2), (2, 2)] {
        assert_eq!(px(&g, 2, x, y), CLEAR, "({x},{y})");
    }
    assert_eq!(px(&g, 2, 0, 0), RED);
    assert_eq!(px(&g, 2, 3, 3), RED);
    assert_eq!(px(&g, 2, 3, 0), BLUE);
}

#[test]
fn disposal_previous_restores_the_canvas() {
    let base = f(0, 0, 4, 4, 0);
    let mut over = f(0, 0, 2, 2, 1);
    over.dispose = DisposalMethod::Previous;
    let next = f(3, 3, 1, 1, 2);
    let g = decode_gif(&encode(4, 4, vec![base, over, next]), &DecodeLimits::default()).unwrap();
    assert_eq!(px(&g, 1, 0, 0), GREEN);
    assert_eq!(px(&g, 2, 0, 0), RED, "restored to frame 1's canvas");
    assert_eq!(px(&g, 2, 1, 1), RED);
    assert_eq!(px(&g, 2, 3, 3), BLUE);
}

#[test]
fn disposal_previous_on_first_frame_restores_transparent() {
    let mut first = f(0, 0, 2, 2, 0);
    first.dispose = DisposalMethod::Previous;
    let second = f(1, 1, 1, 1, 1);
    let g = decode_gif(&encode(2, 2, vec![first, second]), &DecodeLimits::default()).unwrap();
    assert_eq!(px(&g, 0, 0, 0), RED);
    assert_eq!(px(&g, 1, 0, 0), CLEAR);
    assert_eq!(px(&g, 1, 1, 1), GREEN);
}

#[test]
fn transparent_index_shows_the_canvas_below() {
    let base = f(0, 0, 3, 1, 0);
    let mut over = f(0, 0, 3, 1, 1);
    over.pixels = vec![1, 3, 1];
    over.transparent = Some(3);
    let g = decode_gif(&encode(3, 1, vec![base, over]), &DecodeLimits::default()).unwrap();
    assert_eq!(px(&g, 1, 0, 0), GREEN);
    assert_eq!(px(&g, 1, 1, 0), RED, "white index is transparent");
    assert_eq!(px(&g, 1, 2, 0), GREEN);
    // Transparent on an empty canvas stays transparent.
    let mut only = f(0, 0, 2, 1, 3);
    only.pixels = vec![3, 2];
    only.transparent = Some(3);
    let g = decode_gif(&encode(2, 1, vec![only]), &DecodeLimits::default()).unwrap();
    assert_eq!(px(&g, 0, 0, 0), CLEAR);
    assert_eq!(px(&g, 0, 1, 0), BLUE);
}

#[test]
fn local_palette_overrides_the_global_one() {
    let base = f(0, 0, 2, 1, 0);
    let mut local = f(0, 0, 2, 1, 0);
    local.pixels = vec![0, 1];
    local.palette = Some(vec![10, 20, 30, 40, 50, 60]);
    let after = f(0, 0, 1, 1, 2);
    let g = decode_gif(&encode(2, 1, vec![base, local, after]), &DecodeLimits::default()).unwrap();
    assert_eq!(px(&g, 0, 0, 0), RED);
    assert_eq!(px(&g, 1, 0, 0), [10, 20, 30, 255]);
    assert_eq!(px(&g, 1, 1, 0), [40, 50, 60, 255]);
    // The next frame is back on the global palette.
    assert_eq!(px(&g, 2, 0, 0), BLUE);
    assert_eq!(px(&g, 2, 1, 0), [40, 50, 60, 255]);
}

#[test]
fn interlaced_frames_are_deinterlaced() {
    // Narrow sizes included: gif 0.14.2's own de-interlacer fails on some (3×11).
    let colours = [RED, GREEN, BLUE, [255, 255, 255, 255]];
    for w in 1..=9u16 {
        for h in 1..=17u16 {
            let mut fr = f(0, 0, w, h, 0);
            // Row y gets colour y % 4, column parity flips it, so any mix-up shows.
            fr.pixels = (0..h).flat_map(|y| (0..w).map(move |x| ((y + x % 2) % 4) as u8)).collect();
            fr.interlaced = true;
            let g = decode_gif(&encode(w, h, vec![fr]), &DecodeLimits::default())
                .unwrap_or_else(|e| panic!("{w}×{h}: {e}"));
            for y in 0..u32::from(h) {
                for x in 0..u32::from(w) {
                    assert_eq!(px(&g, 0, x, y), colours[((y + x % 2) % 4) as usize], "{w}×{h} at ({x},{y})");
                }
            }
        }
    }
}

#[test]
fn frames_outside_the_screen_are_clipped() {
    let base = f(0, 0, 4, 4, 0);
    let mut big = f(2, 2, 5, 5, 1);
    big.dispose = DisposalMethod::Background;
    let far = f(10, 10, 2, 2, 2);
    let g = decode_gif(&encode(4, 4, vec![base, big, far]), &DecodeLimits::default()).unwrap();
    assert_eq!(px(&g, 1, 1, 1), RED);
    assert_eq!(px(&g, 1, 2, 2), GREEN);
    assert_eq!(px(&g, 1, 3, 3), GREEN);
    assert_eq!(px(&g, 2, 3, 3), CLEAR);
    assert_eq!(px(&g, 2, 1, 3), RED);
    assert_eq!(g.frames.len(), 3);
    assert!(g.frames.iter().all(|fr| fr.rgba.len() == 64));
}

#[test]
fn delays_are_per_frame_and_tiny_ones_become_100ms() {
    let mut a = f(0, 0, 1, 1, 0);
    a.delay = 0;
    let mut b = f(0, 0, 1, 1, 1);
    b.delay = 1;
    let mut c = f(0, 0, 1, 1, 2);
    c.delay = 2;
    let mut d = f(0, 0, 1, 1, 2);
    d.delay = 35;
    let g = decode_gif(&encode(1, 1, vec![a, b, c, d]), &DecodeLimits::default()).unwrap();
    let delays: Vec<u32> = g.frames.iter().map(|fr| fr.delay_ms).collect();
    assert_eq!(delays, vec![100, 100, 20, 350]);
}

#[test]
fn limits_are_enforced_with_clear_errors() {
    let bytes = encode(8, 4, vec![f(0, 0, 8, 4, 0), f(0, 0, 8, 4, 1), f(0, 0, 8, 4, 2)]);
    let lim = DecodeLimits { max_width: 7, ..DecodeLimits::default() };
    assert_eq!(decode_gif(&bytes, &lim).unwrap_err(), MotionError::LimitExceeded { limit: "width", value: 8, max: 7 });
    let lim = DecodeLimits { max_height: 3, ..DecodeLimits::default() };
    assert!(matches!(decode_gif(&bytes, &lim), Err(MotionError::LimitExceeded { limit: "height", .. })));
    let lim = DecodeLimits { max_frames: 2, ..DecodeLimits::default() };
    let e = decode_gif(&bytes, &lim).unwrap_err();
    assert_eq!(e, MotionError::LimitExceeded { limit: "frame count", value: 3, max: 2 });
    assert!(e.to_string().contains("frame count"), "{e}");
    let lim = DecodeLimits { max_total_pixels: 80, ..DecodeLimits::default() };
    assert_eq!(
        decode_gif(&bytes, &lim).unwrap_err(),
        MotionError::LimitExceeded { limit: "total pixels", value: 96, max: 80 }
    );
    assert!(decode_gif(&bytes, &DecodeLimits { max_total_pixels: 96, ..DecodeLimits::default() }).is_ok());
}

#[test]
fn huge_screen_is_rejected_before_allocating() {
    // A header claiming 65535×65535 with nothing behind it.
    let mut bytes = b"GIF89a".to_vec();
    bytes.extend_from_slice(&[0xFF, 0xFF, 0xFF, 0xFF, 0x00, 0x00, 0x00, 0x3B]);
    assert!(matches!(
        decode_gif(&bytes, &DecodeLimits::default()),
        Err(MotionError::LimitExceeded { limit: "width", value: 65535, max: 4096 })
    ));
}

#[test]
fn other_files_and_empty_gifs_are_clear_errors() {
    let e = decode_gif(b"\x89PNG\r\n\x1a\n0000", &DecodeLimits::default()).unwrap_err();
    assert!(matches!(&e, MotionError::NotGif(m) if m.contains("PNG")), "{e}");
    assert!(matches!(decode_gif(b"", &DecodeLimits::default()), Err(MotionError::NotGif(_))));
    assert!(matches!(decode_gif(b"GIF89a", &DecodeLimits::default()), Err(MotionError::Corrupt(_))));
    // A valid header and palette, then the trailer: no frames.
    let empty = encode(4, 4, vec![]);
    assert_eq!(decode_gif(&empty, &DecodeLimits::default()).unwrap_err(), MotionError::NoFrames);
}

#[test]
fn missing_trailer_is_tolerated() {
    let mut bytes = encode(4, 4, vec![f(0, 0, 4, 4, 0), f(0, 0, 2, 2, 1)]);
    assert_eq!(bytes.pop(), Some(0x3B));
    let g = decode_gif(&bytes, &DecodeLimits::default()).unwrap();
    assert_eq!(g.frames.len(), 2);
}

/// Every prefix of a GIF either decodes (cut after a whole frame) or gives an error;
/// nothing panics.
fn check_prefixes(bytes: &[u8], full_frames: usize, step: usize) {
    let lim = DecodeLimits::default();
    for cut in (0..bytes.len()).step_by(step) {
        match decode_gif(&bytes[..cut], &lim) {
            Ok(g) => assert!(g.frames.len() <= full_frames && !g.frames.is_empty()),
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}

#[test]
fn truncated_and_random_bytes_never_panic() {
    let mut frames = Vec::new();
    for i in 0..6u16 {
        let mut fr = f(i, i, 20, 20, (i % 3) as u8);
        fr.pixels = (0..400u32).map(|p| ((p * 7 + u32::from(i)) % 4) as u8).collect();
        fr.interlaced = i % 2 == 1;
        fr.transparent = (i == 3).then_some(0);
        frames.push(fr);
    }
    let bytes = encode(32, 32, frames);
    check_prefixes(&bytes, 6, 1);
    // Flipped bytes in the middle of the stream.
    let mut state = 0x1234_5678u32;
    let mut rnd = || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state
    };
    for _ in 0..500 {
        let mut b = bytes.clone();
        for _ in 0..3 {
            let i = rnd() as usize % b.len();
            b[i] = rnd() as u8;
        }
        let _ = decode_gif(&b, &DecodeLimits::default());
    }
    // Random data, with and without a GIF signature.
    for len in [1usize, 13, 100, 1000, 5000] {
        let mut b: Vec<u8> = (0..len).map(|_| rnd() as u8).collect();
        let _ = decode_gif(&b, &DecodeLimits::default());
        b.splice(0..0, b"GIF89a\x10\x00\x10\x00".iter().copied());
        let _ = decode_gif(&b, &DecodeLimits::default());
    }
}

fn driving_dir() -> Option<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/driving");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("skipping: {} is absent", dir.display());
        None
    }
}

#[test]
fn real_driving_gifs_decode() {
    let Some(dir) = driving_dir() else { return };
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "gif"))
        .collect();
    names.sort();
    assert_eq!(names.len(), 23);
    for p in &names {
        let bytes = std::fs::read(p).unwrap();
        let g = decode_gif(&bytes, &DecodeLimits::default()).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!((g.width, g.height), (256, 256), "{}", p.display());
        assert!(!g.frames.is_empty());
        assert!(g.frames.iter().all(|f| f.rgba.len() == 256 * 256 * 4 && f.delay_ms > 0));
    }
    // A real file cut at many points.
    let bytes = std::fs::read(&names[0]).unwrap();
    let full = decode_gif(&bytes, &DecodeLimits::default()).unwrap().frames.len();
    check_prefixes(&bytes, full, bytes.len() / 97 + 1);
}
