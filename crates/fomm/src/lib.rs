//! FOMM's key point detector (Siarohin et al., "First Order Motion Model for Image
//! Animation", NeurIPS 2019), the model the Wakey-Wakey paper used, on the CPU with
//! candle.
//!
//! - [`KpDetector`]: the network, loaded from safetensors with the checkpoint's
//!   `kp_detector` tensor names (`scripts/fomm-to-safetensors.py` converts
//!   `mgif-cpk.pth.tar`).
//! - [`FommDetector`]: frames to key points: composited GIF frames or any RGBA image
//!   (the rendered rest text: the paper's "source key points") are resampled to
//!   256×256 over white, detected, and mapped back to pixels. It is a
//!   [`KeypointSource`], so it drops in where the built-in tracker goes.
//! - [`normalize_kp`]: FOMM's relative (with or without Jacobians, with
//!   `adapt_movement_scale`) and absolute modes, and [`text_motion`], which turns them
//!   into key point tracks the Wakey pipeline's own modes reproduce exactly.
//!
//! No I/O: weights come in as bytes.
//!
//! Detection needs the converted weights; the coordinate maps and FOMM's modes do not:
//!
//! ```
//! use wakey_fomm::{normalize_kp, normalized_to_pixels, pixels_to_normalized, Keypoints, NormalizeOptions, INPUT_SIZE};
//!
//! // The detector's [-1, 1] square, mapped onto a 512×256 image's pixels and back.
//! let p = normalized_to_pixels([-1.0, 1.0], 512, 256, INPUT_SIZE);
//! let back = pixels_to_normalized(p, 512, 256, INPUT_SIZE);
//! assert!((back[0] + 1.0).abs() < 1e-12 && (back[1] - 1.0).abs() < 1e-12);
//!
//! // Relative mode: the source follows the driving motion since the first frame, scaled
//! // by √(hull area ratio). The source is half the driving size, so a move of 0.1 is 0.05.
//! let kp = |pts: &[[f64; 2]]| Keypoints { value: pts.to_vec(), jacobian: None };
//! let driving_first = kp(&[[-0.5, -0.5], [0.5, -0.5], [0.0, 0.5]]);
//! let driving_now = kp(&[[-0.4, -0.5], [0.6, -0.5], [0.1, 0.5]]);
//! let source = kp(&[[-0.25, -0.25], [0.25, -0.25], [0.0, 0.25]]);
//! let moved = normalize_kp(&source, &driving_now, &driving_first, NormalizeOptions::relative_points())?;
//! assert!((moved.value[0][0] - (-0.25 + 0.05)).abs() < 1e-12);
//! assert_eq!(moved.value[0][1], -0.25);
//! # Ok::<(), wakey_fomm::FommError>(())
//! ```

#![warn(missing_docs)]

mod image;
mod model;
mod normalize;

use candle_core::{Device, Tensor};
use thiserror::Error;
use wakey_core::{KeypointTracks, Point, Rect};
use wakey_motion::{foreground_mask, DecodedGif, KeypointSource, MotionError};

pub use crate::image::{normalized_to_pixels, pixels_to_normalized, rgba_to_input};
pub use crate::model::{blur_kernel, Config, Forward, KpDetector};
pub use crate::normalize::{adapt_movement_scale, convex_hull_area, normalize_kp, Keypoints, NormalizeOptions};

/// The input size FOMM's detectors are trained on.
pub const INPUT_SIZE: usize = 256;

/// What can go wrong, with a message a user can act on.
#[derive(Debug, Error)]
pub enum FommError {
    /// The safetensors bytes cannot be read, lack a tensor, have a wrong shape, or hold
    /// NaN or infinity.
    #[error("cannot use the FOMM weights: {0}")]
    Weights(String),
    /// A [`Config`] value is out of the supported range.
    #[error("bad FOMM detector configuration: {0}")]
    Config(String),
    /// Bad images or key points: wrong buffer size, mismatched counts, degenerate hulls.
    #[error("bad input for the FOMM detector: {0}")]
    Input(String),
    /// A tensor operation failed inside candle.
    #[error("FOMM detector: {0}")]
    Tensor(#[from] candle_core::Error),
}

impl From<FommError> for MotionError {
    fn from(e: FommError) -> Self {
        MotionError::InvalidParams(e.to_string())
    }
}

/// Runs a [`KpDetector`] on images of any size.
#[derive(Debug, Clone)]
pub struct FommDetector {
    model: KpDetector,
    /// Frames per forward pass (memory against per-call overhead).
    pub batch: usize,
    /// The GIF's background colour for the character's box (the layout map), when
    /// the automatic guess fails.
    pub background: Option<[u8; 3]>,
}

impl FommDetector {
    /// Wraps a loaded network, 4 frames per pass, background guessed per GIF.
    pub fn new(model: KpDetector) -> Self {
        FommDetector { model, batch: 4, background: None }
    }

    /// Loads the detector from safetensors bytes (see [`KpDetector::from_safetensors`]).
    pub fn from_safetensors(bytes: &[u8]) -> Result<Self, FommError> {
        Ok(Self::new(KpDetector::from_safetensors(bytes)?))
    }

    /// The network this detector runs.
    pub fn model(&self) -> &KpDetector {
        &self.model
    }

    /// Detects key points on one straight-alpha RGBA image (transparent = white).
    pub fn detect_rgba(&self, rgba: &[u8], width: u32, height: u32) -> Result<Keypoints, FommError> {
        let mut v = self.detect_many(&[(rgba, width, height)])?;
        Ok(v.pop().expect("one image in, one out"))
    }

    /// Detects key points on several RGBA images, `batch` at a time.
    pub fn detect_many(&self, images: &[(&[u8], u32, u32)]) -> Result<Vec<Keypoints>, FommError> {
        let mut out = Vec::with_capacity(images.len());
        for chunk in images.chunks(self.batch.max(1)) {
            let mut data = Vec::with_capacity(chunk.len() * 3 * INPUT_SIZE * INPUT_SIZE);
            for &(rgba, w, h) in chunk {
                check_image(rgba, w, h)?;
                data.extend(rgba_to_input(rgba, w, h, INPUT_SIZE));
            }
            let x = Tensor::from_vec(data, (chunk.len(), 3, INPUT_SIZE, INPUT_SIZE), &Device::Cpu)?;
            let f = self.model.forward(&x)?;
            let value: Vec<Vec<Vec<f32>>> = f.value.to_vec3()?;
            let jac: Option<Vec<Vec<Vec<f32>>>> = match &f.jacobian {
                Some(j) => Some(j.flatten_from(2)?.to_vec3()?),
                None => None,
            };
            for (i, v) in value.iter().enumerate() {
                let kp = Keypoints {
                    value: v.iter().map(|p| [f64::from(p[0]), f64::from(p[1])]).collect(),
                    jacobian: jac.as_ref().map(|j| {
                        j[i].iter()
                            .map(|m| [[f64::from(m[0]), f64::from(m[1])], [f64::from(m[2]), f64::from(m[3])]])
                            .collect()
                    }),
                };
                if kp.value.iter().flatten().any(|c| !c.is_finite()) {
                    return Err(FommError::Weights("the detector produced NaN key points".into()));
                }
                out.push(kp);
            }
        }
        Ok(out)
    }

    /// Key points in [-1,1] on every composited frame of the GIF.
    pub fn detect_gif(&self, gif: &DecodedGif) -> Result<Vec<Keypoints>, FommError> {
        if gif.frames.is_empty() {
            return Err(FommError::Input("the GIF has no frames".into()));
        }
        let images: Vec<(&[u8], u32, u32)> =
            gif.frames.iter().map(|f| (f.rgba.as_slice(), gif.width, gif.height)).collect();
        self.detect_many(&images)
    }

    /// Detections (FOMM's absolute key points) as tracks in GIF pixels. The subject
    /// box is the character's foreground on frame 1, as the tracker gives it.
    pub fn tracks(&self, gif: &DecodedGif) -> Result<KeypointTracks, FommError> {
        let kps = self.detect_gif(gif)?;
        Ok(self.tracks_from(gif, &kps))
    }

    /// [`FommDetector::tracks`] from detections already made by [`FommDetector::detect_gif`].
    pub fn tracks_from(&self, gif: &DecodedGif, kps: &[Keypoints]) -> KeypointTracks {
        let frames = kps
            .iter()
            .map(|k| {
                k.value
                    .iter()
                    .map(|&v| {
                        let [x, y] = normalized_to_pixels(v, gif.width, gif.height, INPUT_SIZE);
                        Point::new(x, y)
                    })
                    .collect()
            })
            .collect();
        let subject = foreground_mask(gif, 0, self.background).ok().and_then(|m| m.bounds());
        KeypointTracks { width: gif.width, height: gif.height, frames, confidence: None, subject }
    }
}

impl KeypointSource for FommDetector {
    fn keypoints(&self, gif: &DecodedGif) -> Result<KeypointTracks, MotionError> {
        Ok(self.tracks(gif)?)
    }
}

fn check_image(rgba: &[u8], w: u32, h: u32) -> Result<(), FommError> {
    if w == 0 || h == 0 || rgba.len() as u64 != u64::from(w) * u64::from(h) * 4 {
        return Err(FommError::Input(format!(
            "an RGBA image of {w}×{h} needs {} bytes, got {}",
            4 * w * h,
            rgba.len()
        )));
    }
    Ok(())
}

/// The text side of FOMM's modes: the raster the source key points were detected on
/// (e.g. the rest text rendered on a square canvas) and the text's ink box on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourceRaster {
    /// Raster width, in pixels.
    pub width: u32,
    /// Raster height, in pixels.
    pub height: u32,
    /// The text's box in raster pixels; the pipeline maps this box onto the outline's
    /// box, so it must be the outline's box under the raster's transform.
    pub text_box: Rect,
}

/// FOMM's motion transfer for text: `normalize_kp(source, driving_f, driving_1, opts)`
/// for every frame, as tracks in raster pixels with `subject = text_box`.
///
/// Fed to the pipeline with `text_anchors` = the source key points in text units, its
/// modes reproduce FOMM's: relative mode gives `source + s·(normalized motion)`
/// (so use `opts` with relative movement), absolute mode puts the text's key points on
/// the driving ones (use [`NormalizeOptions::absolute`]).
pub fn text_motion(
    source: &Keypoints,
    raster: SourceRaster,
    driving: &[Keypoints],
    opts: NormalizeOptions,
) -> Result<KeypointTracks, FommError> {
    let first = driving.first().ok_or_else(|| FommError::Input("no driving frames".into()))?;
    let frames = driving
        .iter()
        .map(|d| {
            let kp = normalize_kp(source, d, first, opts)?;
            Ok(kp
                .value
                .iter()
                .map(|&v| {
                    let [x, y] = normalized_to_pixels(v, raster.width, raster.height, INPUT_SIZE);
                    Point::new(x, y)
                })
                .collect())
        })
        .collect::<Result<Vec<Vec<Point>>, FommError>>()?;
    Ok(KeypointTracks {
        width: raster.width,
        height: raster.height,
        frames,
        confidence: None,
        subject: Some(raster.text_box),
    })
}

/// Source key points in raster pixels (for `text_anchors`, through the raster's
/// inverse transform).
pub fn source_pixels(source: &Keypoints, raster: SourceRaster) -> Vec<Point> {
    source
        .value
        .iter()
        .map(|&v| {
            let [x, y] = normalized_to_pixels(v, raster.width, raster.height, INPUT_SIZE);
            Point::new(x, y)
        })
        .collect()
}
