//! Hostile and broken inputs, built by code, for the bad-input catalogue tests of the
//! CLI and the server (issue #10).
//!
//! Every builder is deterministic and returns bytes (or text) to feed to Wakey as a user
//! would: as a file on disk or an upload. Valid-but-hostile GIFs are written with the
//! `gif` crate; broken ones are valid files cut or patched at a known place.
//!
//! ```
//! use wakey_synth::bad;
//! let gif = bad::truncated_gif();
//! assert!(gif.starts_with(b"GIF89a"));
//! assert!(gif.len() < bad::small_gif(3).len());
//! ```

use std::borrow::Cow;

use gif::{DisposalMethod, Encoder, Frame, Repeat};

/// Palette of the small GIFs: white background, a dark character, a red accent.
const PALETTE: [u8; 12] = [255, 255, 255, 40, 40, 60, 220, 60, 40, 120, 180, 90];

/// Side of the small GIFs' logical screen, in pixels.
pub const SMALL_SIDE: u16 = 64;

/// A valid GIF of `frames` frames, 64×64, a dark disc with a red dot moving on white:
/// enough of a character for the tracker. `frames == 0` gives a header-only GIF
/// (see [`zero_frame_gif`]).
pub fn small_gif(frames: usize) -> Vec<u8> {
    let s = SMALL_SIDE;
    let mut enc = Encoder::new(Vec::new(), s, s, &PALETTE).expect("in-memory GIF encoder");
    enc.set_repeat(Repeat::Infinite).expect("in-memory write");
    for f in 0..frames {
        let t = f as f64 / frames.max(1) as f64 * std::f64::consts::TAU;
        let (cx, cy) = (32.0 + 6.0 * t.cos(), 34.0 + 4.0 * t.sin());
        let mut px = vec![0u8; usize::from(s) * usize::from(s)];
        for y in 0..usize::from(s) {
            for x in 0..usize::from(s) {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                if dx * dx / 196.0 + dy * dy / 324.0 <= 1.0 {
                    px[y * usize::from(s) + x] = 1;
                }
                let (ex, ey) = (x as f64 - cx - 5.0, y as f64 - cy + 8.0);
                if ex * ex + ey * ey <= 9.0 {
                    px[y * usize::from(s) + x] = 2;
                }
            }
        }
        let frame = Frame { width: s, height: s, delay: 8, buffer: Cow::Owned(px), ..Frame::default() };
        enc.write_frame(&frame).expect("in-memory write");
    }
    enc.into_inner().expect("in-memory write")
}

/// A GIF with a screen, a palette and a trailer but no image at all.
pub fn zero_frame_gif() -> Vec<u8> {
    small_gif(0)
}

/// A valid one-frame GIF (a still image: nothing to mimic, but nothing broken either).
pub fn one_frame_gif() -> Vec<u8> {
    small_gif(1)
}

/// A valid GIF of `frames` tiny frames: a 16×16 screen where every frame is a 1×1 patch
/// that moves around. With `frames = 10_000` the file is about 250 KB.
pub fn many_frames_gif(frames: usize) -> Vec<u8> {
    let mut enc = Encoder::new(Vec::new(), 16, 16, &PALETTE).expect("in-memory GIF encoder");
    // Frame 1 covers the screen so there is a background to composite onto.
    let first = Frame { width: 16, height: 16, buffer: Cow::Owned(vec![0u8; 256]), delay: 2, ..Frame::default() };
    enc.write_frame(&first).expect("in-memory write");
    for f in 1..frames {
        let frame = Frame {
            width: 1,
            height: 1,
            left: (f % 16) as u16,
            top: ((f / 16) % 16) as u16,
            delay: 2,
            buffer: Cow::Owned(vec![1 + (f % 2) as u8]),
            ..Frame::default()
        };
        enc.write_frame(&frame).expect("in-memory write");
    }
    enc.into_inner().expect("in-memory write")
}

/// A valid GIF whose logical screen is `width × height` (e.g. 30,000 × 30,000) holding one
/// 1×1 frame: a few dozen bytes that ask a compositing decoder for `width·height·4` bytes.
pub fn huge_screen_gif(width: u16, height: u16) -> Vec<u8> {
    let mut enc = Encoder::new(Vec::new(), width, height, &PALETTE).expect("in-memory GIF encoder");
    let frame = Frame { width: 1, height: 1, buffer: Cow::Owned(vec![1]), ..Frame::default() };
    enc.write_frame(&frame).expect("in-memory write");
    enc.into_inner().expect("in-memory write")
}

/// An LZW bomb: a 64×64 screen whose `frames` frames are each `side × side` pixels of one
/// colour (clipped to the screen when composited). LZW packs a uniform frame into a few
/// KB, so a file of ~`frames × 12` KB (side 4096) makes the decoder inflate
/// `frames × side²` pixels. The default [`bomb_gif`] decodes to 335 million pixels.
pub fn lzw_bomb_gif(side: u16, frames: usize) -> Vec<u8> {
    let mut enc = Encoder::new(Vec::new(), SMALL_SIDE, SMALL_SIDE, &PALETTE).expect("in-memory GIF encoder");
    let mut frame = Frame {
        width: side,
        height: side,
        buffer: Cow::Owned(vec![1u8; usize::from(side) * usize::from(side)]),
        ..Frame::default()
    };
    // Compress once and write the same frame again and again.
    frame.make_lzw_pre_encoded();
    for f in 0..frames {
        frame.dispose = if f % 2 == 0 { DisposalMethod::Keep } else { DisposalMethod::Background };
        enc.write_lzw_pre_encoded_frame(&frame).expect("in-memory write");
    }
    enc.into_inner().expect("in-memory write")
}

/// [`lzw_bomb_gif`] with 20 frames of 4096×4096 (about 200 KB, 335 Mpx when decoded).
pub fn bomb_gif() -> Vec<u8> {
    lzw_bomb_gif(4096, 20)
}

/// A valid 3-frame GIF cut in the middle of its second frame's image data.
pub fn truncated_gif() -> Vec<u8> {
    let full = small_gif(3);
    let one = small_gif(1);
    // The 1-frame file is the 3-frame one's first part up to its trailer (same header and
    // first frame), so cutting a little past it lands inside frame 2.
    let cut = (one.len() - 1 + (full.len() - one.len()) / 6).min(full.len() - 2);
    full[..cut].to_vec()
}

/// A GIF whose only frame has impossible LZW data: with a minimum code size of 2 the
/// first code read is 7, past the end of the code table.
pub fn bad_lzw_gif() -> Vec<u8> {
    let mut enc = Encoder::new(Vec::new(), 8, 8, &PALETTE).expect("in-memory GIF encoder");
    let frame = Frame { width: 8, height: 8, buffer: Cow::Owned(vec![2, 0xFF, 0xFF, 0xFF, 0xFF]), ..Frame::default() };
    enc.write_lzw_pre_encoded_frame(&frame).expect("in-memory write");
    enc.into_inner().expect("in-memory write")
}

/// A valid 2-frame GIF followed by a block of an unknown type (0x99) instead of the
/// trailer or a third frame.
pub fn bad_block_gif() -> Vec<u8> {
    let mut bytes = small_gif(2);
    bytes.pop(); // the trailer
    bytes.extend_from_slice(&[0x99, 0x04, 1, 2, 3, 4, 0x00, 0x3B]);
    bytes
}

/// A real 32×32 PNG image: what a user sends when they rename `cat.png` to `cat.gif`.
pub fn png_bytes() -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, 32, 32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().expect("in-memory PNG");
        let data: Vec<u8> = (0..32 * 32).flat_map(|i| [(i % 32 * 8) as u8, (i / 32 * 8) as u8, 128]).collect();
        w.write_image_data(&data).expect("in-memory PNG");
    }
    out
}

/// Other files users put behind a `.gif` name, with a short label: a PNG, a JPEG start,
/// plain text and an empty file.
pub fn not_gifs() -> Vec<(&'static str, Vec<u8>)> {
    vec![
        ("png", png_bytes()),
        ("jpeg", vec![0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10, b'J', b'F', b'I', b'F', 0, 1, 1, 0, 0, 1, 0, 1, 0, 0]),
        ("text", b"this is not an image\n".to_vec()),
        ("empty", Vec::new()),
    ]
}

// ---------------------------------------------------------------- fonts

/// A font cut to its first third: the table directory promises tables the file no
/// longer holds.
pub fn truncated_font(font: &[u8]) -> Vec<u8> {
    font[..font.len() / 3].to_vec()
}

/// A font whose table directory is intact but whose table data is overwritten with a
/// repeating byte pattern: every table is there and garbage.
pub fn garbled_font(font: &[u8]) -> Vec<u8> {
    let mut out = font.to_vec();
    let dir_end = 12 + 16 * usize::from(u16::from_be_bytes([font[4], font[5]]));
    for (i, b) in out.iter_mut().enumerate().skip(dir_end) {
        *b = (i * 151 % 251) as u8;
    }
    out
}

/// Bytes that start like a TrueType font (`00 01 00 00`) and go on as nonsense.
pub fn fake_font() -> Vec<u8> {
    let mut out = vec![0x00, 0x01, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00];
    out.extend((0..500u32).map(|i| (i * 37 % 256) as u8));
    out
}

/// A TrueType collection (`ttcf`, version 1) with `faces` faces that all share the tables
/// of one sfnt font (e.g. the bundled Inter), so face 0 and face N render alike.
///
/// Returns `None` when `font` is not a plain sfnt (TTF/OTF) font.
pub fn collection_from(font: &[u8], faces: u32) -> Option<Vec<u8>> {
    let be16 = |o: usize| font.get(o..o + 2).map(|b| u16::from_be_bytes([b[0], b[1]]));
    let be32 = |o: usize| font.get(o..o + 4).map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]));
    let tag = be32(0)?;
    if tag != 0x0001_0000 && tag != u32::from_be_bytes(*b"OTTO") || faces == 0 {
        return None;
    }
    let n = usize::from(be16(4)?);
    let faces_n = faces as usize;
    let header = 12 + 4 * faces_n;
    let dir = 12 + 16 * n;
    let data_start = (header + faces_n * dir + 3) & !3;
    // Table data, each padded to 4 bytes, and where each lands in the new file.
    let mut data = Vec::new();
    let mut records = Vec::with_capacity(n);
    for i in 0..n {
        let r = 12 + 16 * i;
        let (t, sum, off, len) = (be32(r)?, be32(r + 4)?, be32(r + 8)? as usize, be32(r + 12)? as usize);
        let bytes = font.get(off..off.checked_add(len)?)?;
        records.push((t, sum, (data_start + data.len()) as u32, len as u32));
        data.extend_from_slice(bytes);
        while data.len() % 4 != 0 {
            data.push(0);
        }
    }
    let mut out = Vec::with_capacity(data_start + data.len());
    out.extend_from_slice(b"ttcf");
    out.extend_from_slice(&0x0001_0000u32.to_be_bytes());
    out.extend_from_slice(&faces.to_be_bytes());
    for f in 0..faces_n {
        out.extend_from_slice(&((header + f * dir) as u32).to_be_bytes());
    }
    for _ in 0..faces_n {
        out.extend_from_slice(&font[..12]);
        for &(t, sum, off, len) in &records {
            for v in [t, sum, off, len] {
                out.extend_from_slice(&v.to_be_bytes());
            }
        }
    }
    out.resize(data_start, 0);
    out.extend_from_slice(&data);
    Some(out)
}

// ---------------------------------------------------------------- text

/// No characters at all.
pub fn empty_text() -> String {
    String::new()
}

/// Only whitespace and invisible characters: nothing to draw.
pub fn blank_text() -> String {
    " \t\n \u{200B}\n".into()
}

/// `n` characters of ordinary Latin text (words and spaces), e.g. 10,000.
pub fn long_text(n: usize) -> String {
    "Wakey wakey rise and shine ".chars().cycle().take(n).collect()
}

/// Right-to-left text (Hebrew and Arabic) with combining marks (Hebrew points, Arabic
/// harakat). Needs a font with those scripts; Latin with combining marks alone is
/// [`combining_text`].
pub fn rtl_text() -> String {
    "\u{05E9}\u{05B8}\u{05DC}\u{05D5}\u{05B9}\u{05DD} \u{0645}\u{064E}\u{0631}\u{062D}\u{064E}\u{0628}\u{064B}\u{0627}"
        .into()
}

/// Latin letters with combining marks: e + acute, a + ring, n + tilde, stacked marks.
pub fn combining_text() -> String {
    "Cafe\u{0301} A\u{030A}ngstro\u{0308}m n\u{0303}a\u{0323}\u{0302}".into()
}

/// Emoji: a plain one, a ZWJ family sequence, a flag and one with a variation selector.
pub fn emoji_text() -> String {
    "Hi \u{1F600} \u{1F468}\u{200D}\u{1F469}\u{200D}\u{1F467} \u{1F1EB}\u{1F1F7} \u{2764}\u{FE0F}".into()
}

/// Text with control characters among letters: NUL, BEL, ESC, DEL, C1 NEL, a BOM, CR LF,
/// zero-width joiner and a bidi override.
pub fn control_text() -> String {
    "Ab\u{0}c\u{7}d\u{1B}[31me\u{7F}f\u{85}g\u{FEFF}h\r\ni\u{200D}j\u{202E}k".into()
}

/// The text fixture set, each with a short name.
pub fn texts() -> Vec<(&'static str, String)> {
    vec![
        ("empty", empty_text()),
        ("blank", blank_text()),
        ("long-10000", long_text(10_000)),
        ("rtl", rtl_text()),
        ("combining", combining_text()),
        ("emoji", emoji_text()),
        ("control", control_text()),
    ]
}

// ---------------------------------------------------------------- key point JSON

/// Key point JSON for a `width × height` GIF of `frames` frames with `n` points, all on a
/// small circle: valid, the base of the broken variants below.
pub fn keypoints_json(width: u32, height: u32, frames: usize, n: usize) -> String {
    let kp: Vec<String> = (0..frames)
        .map(|f| {
            let pts: Vec<String> = (0..n)
                .map(|k| {
                    let a = k as f64 / n.max(1) as f64 * std::f64::consts::TAU + f as f64 * 0.1;
                    format!("[{:.3},{:.3}]", width as f64 / 2.0 + 10.0 * a.cos(), height as f64 / 2.0 + 10.0 * a.sin())
                })
                .collect();
            format!("[{}]", pts.join(","))
        })
        .collect();
    format!("{{\"width\":{width},\"height\":{height},\"frames\":{frames},\"keypoints\":[{}]}}", kp.join(","))
}

/// [`keypoints_json`] with a `NaN` coordinate on the last frame, as Python's `json.dump`
/// writes it (not valid JSON, but what such files contain).
pub fn keypoints_json_nan(width: u32, height: u32, frames: usize, n: usize) -> String {
    let s = keypoints_json(width, height, frames, n);
    let at = s.rfind("[[").map(|i| i + 2).unwrap_or(0);
    let end = at + s[at..].find(',').unwrap_or(0);
    format!("{}NaN{}", &s[..at], &s[end..])
}

/// Key points for `frames + 3` frames where the GIF has `frames` (the header says so too).
pub fn keypoints_json_wrong_frames(width: u32, height: u32, frames: usize, n: usize) -> String {
    keypoints_json(width, height, frames + 3, n)
}

/// Wrong shapes, each with a label: points with three coordinates, frames with different
/// point counts, a flat list of numbers, an object where the list should be, no frames.
pub fn keypoints_json_wrong_shapes(width: u32, height: u32, frames: usize) -> Vec<(&'static str, String)> {
    let head = format!("\"width\":{width},\"height\":{height},\"frames\":{frames}");
    let rep = |one: &str| vec![one; frames].join(",");
    vec![
        ("three-coordinates", format!("{{{head},\"keypoints\":[{}]}}", rep("[[1,2,3],[4,5,6]]"))),
        (
            "ragged",
            format!(
                "{{{head},\"keypoints\":[{}]}}",
                (0..frames).map(|f| if f % 2 == 0 { "[[1,2],[3,4]]" } else { "[[1,2]]" }).collect::<Vec<_>>().join(",")
            ),
        ),
        ("flat", format!("{{{head},\"keypoints\":[1,2,3,4]}}")),
        ("object", format!("{{{head},\"keypoints\":{{\"x\":1}}}}")),
        ("no-frames", format!("{{{head},\"keypoints\":[]}}")),
    ]
}

// ---------------------------------------------------------------- project JSON

/// A project file as a newer Wakey might write it: version `version` with a field this
/// build does not know. Starts from a real project's JSON (`project`) when given, so only
/// the version differs; otherwise a minimal header.
pub fn future_project_json(project: Option<&str>, version: u32) -> String {
    match project {
        Some(p) => {
            let key = "\"version\":";
            match p.find(key) {
                Some(i) => {
                    let start = i + key.len();
                    let rest = &p[start..];
                    let digits_at = rest.len() - rest.trim_start().len();
                    let len = rest[digits_at..].chars().take_while(|c| c.is_ascii_digit()).count();
                    format!(
                        "{}{}{version}, \"hologram\": true{}",
                        &p[..start],
                        &rest[..digits_at],
                        &rest[digits_at + len..]
                    )
                }
                None => p.to_string(),
            }
        }
        None => format!("{{\"format\":\"wakey-project\",\"version\":{version},\"hologram\":true}}"),
    }
}
