//! The bundled sample character (`wakey demo`, `wakey sample`, the web app's "Try the
//! sample"): a blob drawn by code in [`wakey_synth`], so it needs no file.

use crate::render::Rgba;
use crate::Error;

/// The sample's frames (24 of 80 ms) and their delays in milliseconds.
pub fn frames() -> (Vec<Rgba>, Vec<u32>) {
    let s = wakey_synth::sample_blob();
    let delays = s.frames.iter().map(|f| f.delay_ms).collect();
    let frames = s.frames.into_iter().map(|f| Rgba { width: s.width, height: s.height, data: f.rgba }).collect();
    (frames, delays)
}

/// The sample as GIF bytes, as `wakey sample` writes it.
///
/// ```
/// let gif = wakey::sample::gif().unwrap();
/// assert_eq!(wakey::Limits::default().decode_gif(&gif).unwrap().frames.len(), 24);
/// ```
pub fn gif() -> Result<Vec<u8>, Error> {
    let (frames, delays) = frames();
    Ok(crate::render::encode_gif(&frames, &delays, &Default::default())?)
}
