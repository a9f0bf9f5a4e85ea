//! FOMM's key point detector as a [`TextMotion`] (the `fomm` feature): the GIF's key
//! points, and the text's own key points detected on its rest shape rendered on FOMM's
//! 256×256 canvas, with FOMM's `normalize_kp` carrying the motion onto them (the paper's
//! method). The CLI (`--detector fomm`) and the server (`--fomm-weights`) both use this.

use wakey_core::{KeypointTracks, MotionMode, Outline, Point};
use wakey_fomm::{pixels_to_normalized, FommDetector, Keypoints, NormalizeOptions, SourceRaster, INPUT_SIZE};
use wakey_motion::DecodedGif;
use wakey_render::{Background, Canvas};

use crate::error::Error;
use crate::pipeline::TextMotion;
use crate::settings::Settings;

/// FOMM's detector with the choices of `wakey animate --detector fomm`.
pub struct Fomm {
    /// The loaded detector.
    pub detector: FommDetector,
    /// Detect the text's own key points (the paper); `false` maps the GIF's frame-1 key
    /// points onto the text box, as with the tracker.
    pub text_keypoints: bool,
    /// In relative mode, scale the motion by the key point hulls' areas
    /// (FOMM's `adapt_movement_scale`).
    pub adapt_scale: bool,
}

fn err(e: impl std::fmt::Display) -> Error {
    Error::Invalid(e.to_string())
}

impl Fomm {
    /// Loads the detector from safetensors weights.
    pub fn from_safetensors(bytes: &[u8]) -> Result<Fomm, Error> {
        Ok(Fomm {
            detector: FommDetector::from_safetensors(bytes).map_err(err)?,
            text_keypoints: true,
            adapt_scale: true,
        })
    }
}

impl TextMotion for Fomm {
    fn driving(&self, gif: &DecodedGif) -> Result<KeypointTracks, Error> {
        self.detector.tracks(gif).map_err(err)
    }

    fn text_motion(
        &self,
        outline: &Outline,
        gif: &DecodedGif,
        driving: &KeypointTracks,
        settings: &Settings,
    ) -> Result<Option<(KeypointTracks, Vec<Point>)>, Error> {
        if !self.text_keypoints {
            return Ok(None);
        }
        let kps: Vec<Keypoints> = driving
            .frames
            .iter()
            .map(|f| Keypoints {
                value: f.iter().map(|p| pixels_to_normalized([p.x, p.y], gif.width, gif.height, INPUT_SIZE)).collect(),
                jacobian: None,
            })
            .collect();
        // The rest text on a square canvas (FOMM's source images are 256×256).
        let rest = wakey_core::Animation {
            outline: outline.clone(),
            frames: vec![outline.points.clone()],
            delays_ms: vec![100],
        };
        let n = INPUT_SIZE as u32;
        let canvas = Canvas::fixed(n, n, &rest, 24.0);
        let mut st = crate::export::style_of(&settings.style)?;
        st.background = Background::Color([255, 255, 255, 255]);
        let img = wakey_render::render_frame(&rest, 0, &st, &canvas)?;
        let source = self.detector.detect_rgba(&img.data, img.width, img.height).map_err(err)?;
        let b = Outline::bounds_of(&outline.points);
        let (p0, p1) = (canvas.to_pixel(Point::new(b.x0, b.y0)), canvas.to_pixel(Point::new(b.x1, b.y1)));
        let raster = SourceRaster { width: n, height: n, text_box: wakey_core::Rect::new(p0.x, p0.y, p1.x, p1.y) };
        let opts = match settings.params.deform.solve.mode {
            MotionMode::Relative => {
                NormalizeOptions { adapt_movement_scale: self.adapt_scale, ..NormalizeOptions::relative_points() }
            }
            MotionMode::Absolute => NormalizeOptions::absolute(),
        };
        let tracks = wakey_fomm::text_motion(&source, raster, &kps, opts).map_err(err)?;
        let anchors = wakey_fomm::source_pixels(&source, raster)
            .iter()
            .map(|p| Point::new((p.x - canvas.offset.x) / canvas.scale, (p.y - canvas.offset.y) / canvas.scale))
            .collect();
        Ok(Some((tracks, anchors)))
    }
}
