use image_webp::{ColorType, WebPEncoder};

use crate::apng::{changed_rect, crop, PixelRect};
use crate::{check_frames, RenderError, Rgba};

/// Encodes a lossless animated WebP (RGBA, straight alpha) that loops forever. Every frame is
/// kept with its own delay in milliseconds (0 becomes 100 ms; at most about 4.6 hours).
///
/// image-webp encodes only still images, so each frame is a still VP8L bitstream that we wrap
/// in the extended container ourselves: `RIFF/WEBP`, `VP8X` (animation, alpha), `ANIM` (loop
/// forever), then one `ANMF` per frame. After the first frame only the rectangle that changed
/// is stored (grown to even offsets, as ANMF requires), with blending off and no disposal,
/// so it replaces its region exactly as in [`crate::encode_apng`].
pub fn encode_webp(frames: &[Rgba], delays_ms: &[u32]) -> Result<Vec<u8>, RenderError> {
    encode_webp_loops(frames, delays_ms, 0)
}

/// [`encode_webp`] played `loops` times (0 = forever; the ANIM loop count, at most 65535).
pub fn encode_webp_loops(frames: &[Rgba], delays_ms: &[u32], loops: u32) -> Result<Vec<u8>, RenderError> {
    encode_webp_custom(frames, delays_ms, loops, &encode_still)
}

/// Encodes straight RGBA8 (`width`×`height`) as one complete still WebP file.
pub type StillEncoder<'a> = &'a dyn Fn(&[u8], u32, u32) -> Result<Vec<u8>, RenderError>;

/// The animated WebP container around stills from any encoder: [`encode_webp_loops`] uses
/// image-webp's lossless VP8L; a lossy encoder (libwebp's VP8 with an `ALPH` chunk) plugs in
/// the same way, so this crate stays free of C code. Each still's image chunks (`ALPH`, `VP8 `
/// or `VP8L`) become one `ANMF` frame.
pub fn encode_webp_custom(
    frames: &[Rgba],
    delays_ms: &[u32],
    loops: u32,
    still: StillEncoder<'_>,
) -> Result<Vec<u8>, RenderError> {
    let (w, h) = check_frames(frames, delays_ms)?;
    let has_alpha = frames.iter().any(|f| f.data.chunks_exact(4).any(|p| p[3] < 255));

    let mut body = Vec::new();
    let mut vp8x = vec![0x02 | if has_alpha { 0x10 } else { 0 }, 0, 0, 0];
    vp8x.extend_from_slice(&u24(w - 1));
    vp8x.extend_from_slice(&u24(h - 1));
    push_chunk(&mut body, b"VP8X", &vp8x);
    // Background colour (BGRA, a hint players may ignore) transparent, then the loop count.
    let l = (loops.min(u16::MAX as u32) as u16).to_le_bytes();
    push_chunk(&mut body, b"ANIM", &[0, 0, 0, 0, l[0], l[1]]);

    for (i, f) in frames.iter().enumerate() {
        let r = match i {
            0 => (0, 0, w, h),
            _ => even_origin(changed_rect(&frames[i - 1], f).unwrap_or((0, 0, 1, 1))),
        };
        let still = still(&crop(f, r), r.2, r.3)?;
        let image = image_chunks(&still)
            .ok_or_else(|| RenderError::Webp("the still encoder wrote no VP8 or VP8L image".into()))?;
        let mut anmf = Vec::with_capacity(16 + image.len());
        anmf.extend_from_slice(&u24(r.0 / 2));
        anmf.extend_from_slice(&u24(r.1 / 2));
        anmf.extend_from_slice(&u24(r.2 - 1));
        anmf.extend_from_slice(&u24(r.3 - 1));
        let ms = match delays_ms[i] {
            0 => 100,
            d => d.min(0xFF_FFFF),
        };
        anmf.extend_from_slice(&u24(ms));
        // Bit 1 set: do not blend (replace the region); bit 0 clear: no disposal.
        anmf.push(0b10);
        anmf.extend_from_slice(&image);
        push_chunk(&mut body, b"ANMF", &anmf);
    }

    let size = u32::try_from(body.len() + 4).map_err(|_| RenderError::Webp("the animation exceeds 4 GB".into()))?;
    let mut out = Vec::with_capacity(body.len() + 12);
    out.extend_from_slice(b"RIFF");
    out.extend_from_slice(&size.to_le_bytes());
    out.extend_from_slice(b"WEBP");
    out.extend_from_slice(&body);
    Ok(out)
}

fn encode_still(rgba: &[u8], w: u32, h: u32) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::new();
    WebPEncoder::new(&mut out).encode(rgba, w, h, ColorType::Rgba8).map_err(|e| RenderError::Webp(e.to_string()))?;
    Ok(out)
}

/// ANMF offsets are stored halved, so a rectangle must start at even coordinates.
fn even_origin((x, y, w, h): PixelRect) -> PixelRect {
    (x & !1, y & !1, w + (x & 1), h + (y & 1))
}

fn u24(v: u32) -> [u8; 3] {
    let b = v.to_le_bytes();
    [b[0], b[1], b[2]]
}

/// Appends a RIFF chunk, padded to even length.
fn push_chunk(out: &mut Vec<u8>, fourcc: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(fourcc);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    if data.len() % 2 == 1 {
        out.push(0);
    }
}

/// The image chunks of a still WebP, headers included: `ALPH` (if any) and `VP8 `, or `VP8L`.
fn image_chunks(webp: &[u8]) -> Option<Vec<u8>> {
    let mut rest = webp.get(12..)?;
    let mut out = Vec::new();
    let mut has_image = false;
    while rest.len() >= 8 {
        let len = u32::from_le_bytes([rest[4], rest[5], rest[6], rest[7]]) as usize;
        let padded = 8 + len + len % 2;
        let chunk = rest.get(..padded.min(rest.len()))?;
        rest.get(8..8 + len)?;
        match &rest[..4] {
            b"ALPH" => out.extend_from_slice(chunk),
            b"VP8 " | b"VP8L" => {
                out.extend_from_slice(chunk);
                if len % 2 == 1 && chunk.len() < padded {
                    out.push(0);
                }
                has_image = true;
                break;
            }
            _ => {}
        }
        rest = rest.get(padded.min(rest.len())..)?;
    }
    has_image.then_some(out)
}

/// The payload of the first `fourcc` chunk of a RIFF/WEBP file.
#[cfg(test)]
fn find_chunk<'a>(webp: &'a [u8], fourcc: &[u8; 4]) -> Option<&'a [u8]> {
    let mut rest = webp.get(12..)?;
    while rest.len() >= 8 {
        let len = u32::from_le_bytes([rest[4], rest[5], rest[6], rest[7]]) as usize;
        let data = rest.get(8..8 + len)?;
        if &rest[..4] == fourcc {
            return Some(data);
        }
        rest = rest.get(8 + len + len % 2..)?;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn container_helpers() {
        assert_eq!(even_origin((3, 4, 5, 6)), (2, 4, 6, 6));
        assert_eq!(even_origin((0, 1, 1, 1)), (0, 0, 1, 2));
        assert_eq!(u24(0x12_3456), [0x56, 0x34, 0x12]);
        let mut riff = b"RIFF\0\0\0\0WEBP".to_vec();
        push_chunk(&mut riff, b"ABCD", &[1, 2, 3]);
        push_chunk(&mut riff, b"VP8L", &[4]);
        assert_eq!(riff.len(), 12 + 12 + 10);
        assert_eq!(find_chunk(&riff, b"VP8L"), Some(&[4u8][..]));
        assert_eq!(find_chunk(&riff, b"NONE"), None);
        assert_eq!(find_chunk(&riff[..20], b"VP8L"), None);
        // The image chunks keep their headers and padding; other chunks are dropped.
        let mut lossy = b"RIFF\0\0\0\0WEBP".to_vec();
        push_chunk(&mut lossy, b"VP8X", &[0; 10]);
        push_chunk(&mut lossy, b"ALPH", &[7]);
        push_chunk(&mut lossy, b"VP8 ", &[1, 2]);
        assert_eq!(
            image_chunks(&lossy).unwrap(),
            [b"ALPH".as_slice(), &[1, 0, 0, 0, 7, 0], b"VP8 ", &[2, 0, 0, 0, 1, 2]].concat()
        );
        assert_eq!(image_chunks(&riff).unwrap(), [b"VP8L".as_slice(), &[1, 0, 0, 0, 4, 0]].concat());
        assert!(image_chunks(&riff[..24]).is_none());
    }
}
