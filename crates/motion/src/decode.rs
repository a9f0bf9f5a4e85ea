//! The driving input: an animation decoded into fully composited RGBA frames.
//!
//! [`decode_animation`] reads GIF, APNG (and still PNG), animated (and still) WebP from
//! bytes, telling them apart by their magic bytes ([`Format::detect`]), never by a file
//! name. Video (MP4, MOV, WebM, MKV) needs a [`VideoDecoder`], which runs outside this pure
//! code: [`decode_animation_with`] takes one (see the `ffmpeg` feature's
//! `FfmpegDecoder`). Every path gives the same [`DecodedGif`] under the same
//! [`DecodeLimits`], and bad input gives a [`MotionError`], never a panic.

mod apng;
mod gif;
pub mod video;
mod webp;

use std::fmt;

pub use self::gif::decode_gif;
use crate::MotionError;

/// One fully composited frame: the whole logical screen as straight-alpha RGBA8,
/// row-major, `width * height * 4` bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// `width × height × 4` bytes of straight-alpha RGBA8, row by row.
    pub rgba: Vec<u8>,
    /// Display time of this frame. GIF delays of 0 or 1 centiseconds become 100 ms,
    /// as browsers do (such files are made for "as fast as possible" players).
    pub delay_ms: u32,
}

/// A decoded animation: every frame is a full canvas of `width × height`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodedGif {
    /// Logical screen width, in pixels.
    pub width: u32,
    /// Logical screen height, in pixels.
    pub height: u32,
    /// The frames in play order, at least one.
    pub frames: Vec<Frame>,
}

impl DecodedGif {
    /// RGBA of pixel (x, y) on frame `f`; `None` outside the canvas or frame range.
    pub fn pixel(&self, f: usize, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 4;
        let p = self.frames.get(f)?.rgba.get(i..i + 4)?;
        Some([p[0], p[1], p[2], p[3]])
    }
}

/// Bounds that protect against decompression bombs and huge inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DecodeLimits {
    /// Widest screen accepted, in pixels (default 4096).
    pub max_width: u32,
    /// Tallest screen accepted, in pixels (default 4096).
    pub max_height: u32,
    /// Most frames accepted (default 2000).
    pub max_frames: usize,
    /// Bound on width × height × frames of the composited output, and on the pixels of all
    /// frames as stored (which may be larger than the screen).
    pub max_total_pixels: u64,
}

impl Default for DecodeLimits {
    fn default() -> Self {
        Self { max_width: 4096, max_height: 4096, max_frames: 2000, max_total_pixels: 200_000_000 }
    }
}

/// A container the driving input can come in, recognised by its first bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Format {
    /// GIF87a or GIF89a.
    Gif,
    /// PNG, animated (APNG) or still.
    Png,
    /// WebP, animated or still.
    WebP,
    /// ISO base media: MP4, MOV, M4V (an `ftyp` box first).
    Mp4,
    /// Matroska: WebM, MKV (the EBML magic first).
    WebM,
}

impl Format {
    /// The format of `bytes` from their magic bytes, or `None`.
    pub fn detect(bytes: &[u8]) -> Option<Format> {
        if bytes.starts_with(b"GIF87a") || bytes.starts_with(b"GIF89a") {
            Some(Format::Gif)
        } else if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            Some(Format::Png)
        } else if bytes.len() >= 12 && bytes.starts_with(b"RIFF") && &bytes[8..12] == b"WEBP" {
            Some(Format::WebP)
        } else if bytes.len() >= 8 && &bytes[4..8] == b"ftyp" {
            Some(Format::Mp4)
        } else if bytes.starts_with(&[0x1A, 0x45, 0xDF, 0xA3]) {
            Some(Format::WebM)
        } else {
            None
        }
    }

    /// Whether frames of this format come from a [`VideoDecoder`].
    pub fn is_video(self) -> bool {
        matches!(self, Format::Mp4 | Format::WebM)
    }

    /// A short name for messages: `GIF`, `PNG`, `WebP`, `MP4/MOV`, `WebM/MKV`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Gif => "GIF",
            Format::Png => "PNG",
            Format::WebP => "WebP",
            Format::Mp4 => "MP4/MOV",
            Format::WebM => "WebM/MKV",
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Decodes video bytes into frames: kept apart from this crate's pure code, since it may run
/// a program (ffmpeg). It must honour `limits` and composite onto a transparent canvas.
pub trait VideoDecoder {
    /// Decodes `bytes` of a video `format` ([`Format::is_video`]) into composited frames
    /// with display times, or says why not.
    fn decode_video(&self, bytes: &[u8], format: Format, limits: &DecodeLimits) -> Result<DecodedGif, MotionError>;
}

/// Decodes any driving input whose decoding is pure: GIF, PNG/APNG and WebP. Video gives
/// [`MotionError::NeedsVideoDecoder`]; use [`decode_animation_with`] for it.
pub fn decode_animation(bytes: &[u8], limits: &DecodeLimits) -> Result<DecodedGif, MotionError> {
    decode_animation_with(bytes, limits, None)
}

/// [`decode_animation`], with video decoded by `video` when given.
pub fn decode_animation_with(
    bytes: &[u8],
    limits: &DecodeLimits,
    video: Option<&dyn VideoDecoder>,
) -> Result<DecodedGif, MotionError> {
    let format = Format::detect(bytes).ok_or_else(|| MotionError::UnknownFormat(unknown(bytes).into()))?;
    match format {
        Format::Gif => decode_gif(bytes, limits),
        Format::Png => apng::decode_png(bytes, limits),
        Format::WebP => webp::decode_webp(bytes, limits),
        Format::Mp4 | Format::WebM => match video {
            Some(v) => v.decode_video(bytes, format, limits),
            None => Err(MotionError::NeedsVideoDecoder(format)),
        },
    }
}

fn unknown(bytes: &[u8]) -> &'static str {
    if bytes.is_empty() {
        "the file is empty"
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        "it is a JPEG image, which does not move"
    } else if bytes.starts_with(b"GIF") {
        "unknown GIF version (expected GIF87a or GIF89a)"
    } else if bytes.starts_with(b"RIFF") {
        "a RIFF file that is not WebP"
    } else {
        "the first bytes match none of them"
    }
}

pub(crate) fn check_limit(limit: &'static str, value: u64, max: u64) -> Result<(), MotionError> {
    if value > max {
        Err(MotionError::LimitExceeded { limit, value, max })
    } else {
        Ok(())
    }
}

/// Checks a canvas's size against `limits` before anything is allocated: width, height, a
/// non-empty screen and one frame's worth of pixels.
pub(crate) fn check_canvas(format: Format, width: u32, height: u32, limits: &DecodeLimits) -> Result<u64, MotionError> {
    check_limit("width", u64::from(width), u64::from(limits.max_width))?;
    check_limit("height", u64::from(height), u64::from(limits.max_height))?;
    let screen = u64::from(width) * u64::from(height);
    if screen == 0 {
        return Err(MotionError::CorruptInput { format, detail: format!("the canvas is {width}×{height}") });
    }
    check_limit("total pixels", screen, limits.max_total_pixels)?;
    Ok(screen)
}

/// Checks that a frame count (known, or counted so far) fits `limits` on a canvas of
/// `screen` pixels.
pub(crate) fn check_frames(count: u64, screen: u64, limits: &DecodeLimits) -> Result<(), MotionError> {
    check_limit("frame count", count, limits.max_frames as u64)?;
    check_limit("total pixels", screen.saturating_mul(count), limits.max_total_pixels)
}

/// A display time in milliseconds as browsers show it: 10 ms or less means "as fast as
/// possible", shown at 100 ms (the rule GIF delays follow too).
pub(crate) fn display_ms(ms: u64) -> u32 {
    if ms <= 10 {
        100
    } else {
        ms.min(u64::from(u32::MAX)) as u32
    }
}
