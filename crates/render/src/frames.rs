use std::io::{Cursor, Write};

use serde_json::json;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

use crate::canvas::MAX_SIDE;
use crate::raster::{encode_png, write_png};
use crate::{check_frames, RenderError, Rgba};

/// A frame's display time: 0 means "unspecified" and plays as 100 ms, as in the other encoders.
fn play_ms(d: u32) -> u32 {
    if d == 0 {
        100
    } else {
        d
    }
}

/// The frames as a zip of lossless RGBA PNGs, `frame-0000.png` onwards, and `frames.json`:
/// `{"width", "height", "loop": 0, "frames": [{"file", "duration"}]}`, durations in ms and
/// `loop: 0` meaning forever (as in GIF, APNG and WebP). PNGs are stored, not deflated again
/// (they already are); the JSON is deflated. Entries carry the zip epoch as their time, so the
/// same frames always give the same bytes.
pub fn encode_png_zip(frames: &[Rgba], delays_ms: &[u32]) -> Result<Vec<u8>, RenderError> {
    encode_png_zip_loops(frames, delays_ms, 0)
}

/// [`encode_png_zip`] with `loops` in `frames.json` (0 = forever).
pub fn encode_png_zip_loops(frames: &[Rgba], delays_ms: &[u32], loops: u32) -> Result<Vec<u8>, RenderError> {
    let (w, h) = check_frames(frames, delays_ms)?;
    let mut zip = Zipper::new();
    let mut list = Vec::with_capacity(frames.len());
    for (i, f) in frames.iter().enumerate() {
        let file = format!("frame-{i:04}.png");
        zip.add(&file, &encode_png(f)?, false)?;
        list.push(json!({"file": file, "duration": play_ms(delays_ms[i])}));
    }
    let index = json!({"width": w, "height": h, "loop": loops, "frames": list});
    zip.add("frames.json", index.to_string().as_bytes(), true)?;
    zip.finish()
}

/// A sprite sheet: every frame in a grid (`columns` per row, 0 for a near-square grid), no
/// padding, transparency kept (RGBA PNG).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpriteSheet {
    /// The sheet as RGBA PNG bytes.
    pub png: Vec<u8>,
    /// The atlas, in the JSON-array layout of Aseprite and TexturePacker that Phaser and PixiJS
    /// load: `frames[i].frame` = `{x, y, w, h}` in the sheet, `frames[i].duration` in ms,
    /// `meta.image` = the sheet's file name, `meta.size` its size.
    pub json: String,
}

/// Lays the frames out as a [`SpriteSheet`] whose atlas names the image `image_name`.
pub fn sprite_sheet(
    frames: &[Rgba],
    delays_ms: &[u32],
    columns: u32,
    image_name: &str,
) -> Result<SpriteSheet, RenderError> {
    let (w, h) = check_frames(frames, delays_ms)?;
    let n = frames.len() as u32;
    let cols = match columns {
        0 => (n as f64).sqrt().ceil() as u32,
        c => c.min(n),
    }
    .max(1);
    let rows = n.div_ceil(cols);
    let (sw, sh) = (cols as u64 * w as u64, rows as u64 * h as u64);
    if sw > MAX_SIDE as u64 * 4 || sh > MAX_SIDE as u64 * 4 || sw * sh > 1 << 28 {
        return Err(RenderError::BadCanvas {
            width: sw.min(u32::MAX as u64) as u32,
            height: sh.min(u32::MAX as u64) as u32,
        });
    }
    let (sw, sh) = (sw as u32, sh as u32);
    let mut sheet = vec![0u8; sw as usize * sh as usize * 4];
    let mut atlas = Vec::with_capacity(frames.len());
    let row_bytes = w as usize * 4;
    for (i, f) in frames.iter().enumerate() {
        let (x, y) = ((i as u32 % cols) * w, (i as u32 / cols) * h);
        for (r, src) in f.data.chunks_exact(row_bytes).enumerate() {
            let o = ((y as usize + r) * sw as usize + x as usize) * 4;
            sheet[o..o + row_bytes].copy_from_slice(src);
        }
        atlas.push(json!({
            "filename": format!("frame-{i:04}"),
            "frame": {"x": x, "y": y, "w": w, "h": h},
            "rotated": false,
            "trimmed": false,
            "spriteSourceSize": {"x": 0, "y": 0, "w": w, "h": h},
            "sourceSize": {"w": w, "h": h},
            "duration": play_ms(delays_ms[i]),
        }));
    }
    let json = json!({
        "frames": atlas,
        "meta": {
            "app": "wakey",
            "version": "1",
            "image": image_name,
            "format": "RGBA8888",
            "size": {"w": sw, "h": sh},
            "scale": "1",
        },
    });
    Ok(SpriteSheet {
        png: write_png(sw, sh, png::ColorType::Rgba, &sheet)?,
        json: serde_json::to_string_pretty(&json).map_err(|e| RenderError::Zip(e.to_string()))?,
    })
}

/// A [`sprite_sheet`] as one zip: `sprites.png` and `sprites.json`.
pub fn encode_sprites_zip(frames: &[Rgba], delays_ms: &[u32], columns: u32) -> Result<Vec<u8>, RenderError> {
    let sheet = sprite_sheet(frames, delays_ms, columns, "sprites.png")?;
    let mut zip = Zipper::new();
    zip.add("sprites.png", &sheet.png, false)?;
    zip.add("sprites.json", sheet.json.as_bytes(), true)?;
    zip.finish()
}

/// An in-memory zip with deterministic entries.
pub(crate) struct Zipper(ZipWriter<Cursor<Vec<u8>>>);

impl Zipper {
    pub(crate) fn new() -> Zipper {
        Zipper(ZipWriter::new(Cursor::new(Vec::new())))
    }

    pub(crate) fn add(&mut self, name: &str, data: &[u8], deflate: bool) -> Result<(), RenderError> {
        let method = if deflate { CompressionMethod::Deflated } else { CompressionMethod::Stored };
        let opts = SimpleFileOptions::default().compression_method(method).unix_permissions(0o644);
        let err = |e: zip::result::ZipError| RenderError::Zip(e.to_string());
        self.0.start_file(name, opts).map_err(err)?;
        self.0.write_all(data).map_err(|e| RenderError::Zip(e.to_string()))
    }

    pub(crate) fn finish(self) -> Result<Vec<u8>, RenderError> {
        self.0.finish().map(Cursor::into_inner).map_err(|e| RenderError::Zip(e.to_string()))
    }
}
