//! The key point detector a job asks for: the built-in tracker, or FOMM's detector when
//! the server was started with `--fomm-weights` (and built with the `fomm` feature).

use serde::{Deserialize, Serialize};

use crate::error::{ApiError, ApiResult};

/// `detector` in a track or generate request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Detector {
    #[default]
    Tracker,
    Fomm,
}

pub fn not_configured() -> ApiError {
    ApiError::invalid(
        "the FOMM detector is not configured on this server: start it with `wakey serve --fomm-weights \
         kp.safetensors` (a build with --features fomm; see docs/fomm.md)",
    )
}

#[cfg(not(feature = "fomm"))]
pub use off::Fomm;
#[cfg(feature = "fomm")]
pub use on::Fomm;

#[cfg(not(feature = "fomm"))]
mod off {
    use std::path::Path;

    use super::*;
    use wakey::core::{KeypointTracks, Outline};
    use wakey::motion::DecodedGif;

    /// Cannot exist without the feature; the methods keep call sites simple.
    pub enum Fomm {}

    impl Fomm {
        pub fn load(_path: &Path) -> ApiResult<Fomm> {
            Err(ApiError::invalid(
                "this wakey was built without the FOMM detector; rebuild it with \
                 `cargo build --release -p wakey-cli --features fomm` (see docs/fomm.md)",
            ))
        }
        pub fn gif_tracks(&self, _gif: &DecodedGif) -> ApiResult<KeypointTracks> {
            match *self {}
        }
        pub fn run(
            &self,
            _job: &wakey::Job,
            _outline: &Outline,
            _gif: &DecodedGif,
            _tracks: &KeypointTracks,
            _style: &wakey::StyleSettings,
        ) -> ApiResult<wakey::JobResult> {
            match *self {}
        }
    }
}

#[cfg(feature = "fomm")]
mod on {
    use std::path::Path;

    use super::*;
    use wakey::core::{KeypointTracks, Mode, Outline, Point};
    use wakey::motion::DecodedGif;
    use wakey::pipeline::gif_delays;
    use wakey::render::{Background, Canvas};
    use wakey_fomm::{pixels_to_normalized, FommDetector, Keypoints, NormalizeOptions, SourceRaster, INPUT_SIZE};

    pub struct Fomm {
        det: FommDetector,
    }

    fn err(e: impl std::fmt::Display) -> ApiError {
        ApiError::invalid(e.to_string())
    }

    impl Fomm {
        pub fn load(path: &Path) -> ApiResult<Fomm> {
            let bytes = std::fs::read(path)
                .map_err(|e| ApiError::invalid(format!("cannot read the FOMM weights '{}': {e}", path.display())))?;
            let det = FommDetector::from_safetensors(&bytes)
                .map_err(|e| ApiError::invalid(format!("cannot load the FOMM weights '{}': {e}", path.display())))?;
            Ok(Fomm { det })
        }

        /// The GIF's key points in its pixels (what the correction view shows and edits).
        pub fn gif_tracks(&self, gif: &DecodedGif) -> ApiResult<KeypointTracks> {
            self.det.tracks(gif).map_err(err)
        }

        /// The job with the text's own key points, detected on the rest shape rendered on
        /// FOMM's 256×256 canvas (the CLI's `--source-keypoints text`); `tracks` are the
        /// GIF's key points, possibly corrected by hand.
        pub fn run(
            &self,
            job: &wakey::Job,
            outline: &Outline,
            gif: &DecodedGif,
            tracks: &KeypointTracks,
            style: &wakey::StyleSettings,
        ) -> ApiResult<wakey::JobResult> {
            let driving: Vec<Keypoints> = tracks
                .frames
                .iter()
                .map(|f| Keypoints {
                    value: f
                        .iter()
                        .map(|p| pixels_to_normalized([p.x, p.y], gif.width, gif.height, INPUT_SIZE))
                        .collect(),
                    jacobian: None,
                })
                .collect();
            let rest = wakey::core::Animation {
                outline: outline.clone(),
                frames: vec![outline.points.clone()],
                delays_ms: vec![100],
            };
            let n = INPUT_SIZE as u32;
            let canvas = Canvas::fixed(n, n, &rest, 24.0);
            let mut st = wakey::export::style_of(style)?;
            st.background = Background::Color([255, 255, 255, 255]);
            let img = wakey::render::render_frame(&rest, 0, &st, &canvas).map_err(err)?;
            let source = self.det.detect_rgba(&img.data, img.width, img.height).map_err(err)?;
            let b = Outline::bounds_of(&outline.points);
            let (p0, p1) = (canvas.to_pixel(Point::new(b.x0, b.y0)), canvas.to_pixel(Point::new(b.x1, b.y1)));
            let raster = SourceRaster { width: n, height: n, text_box: wakey::core::Rect::new(p0.x, p0.y, p1.x, p1.y) };
            let opts = match job.params.deform.mode {
                // As the CLI's default: motion scaled by the key point hulls' areas.
                Mode::Relative => {
                    NormalizeOptions { adapt_movement_scale: true, ..NormalizeOptions::relative_points() }
                }
                Mode::Absolute => NormalizeOptions::absolute(),
            };
            let text_tracks = wakey_fomm::text_motion(&source, raster, &driving, opts).map_err(err)?;
            let anchors: Vec<Point> = wakey_fomm::source_pixels(&source, raster)
                .iter()
                .map(|p| Point::new((p.x - canvas.offset.x) / canvas.scale, (p.y - canvas.offset.y) / canvas.scale))
                .collect();
            let mut r =
                job.run_with_tracks(outline, &text_tracks, &gif_delays(gif), Some(&anchors), &mut |_, _, _| {})?;
            // The project keeps the GIF's key points, as for the tracker.
            r.tracks = tracks.clone();
            Ok(r)
        }
    }
}
