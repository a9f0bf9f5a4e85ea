//! `--detector tracker|fomm` and `--weights`: FOMM's key point detector, behind the
//! `fomm` cargo feature so the default build stays lean.

use std::path::PathBuf;

#[cfg(not(feature = "fomm"))]
use anyhow::bail;
use anyhow::Result;
use clap::{Args, ValueEnum};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum DetectorKind {
    /// The built-in model-free tracker.
    #[default]
    Tracker,
    /// FOMM's key point detector (the paper's model); needs --weights and a build with
    /// `--features fomm`.
    Fomm,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum SourceKeypoints {
    /// Detect key points on the rendered text too (the paper's "source key points").
    #[default]
    Text,
    /// Map the GIF's frame-1 key points onto the text box (as with the tracker).
    Layout,
}

#[derive(Debug, Args)]
pub struct DetectorArgs {
    /// Where the key points come from: the built-in tracker, or FOMM's detector.
    #[arg(long, value_enum, default_value_t = DetectorKind::Tracker)]
    pub detector: DetectorKind,
    /// FOMM detector weights (safetensors; see scripts/fomm-to-safetensors.py).
    #[arg(long, value_name = "kp.safetensors")]
    pub weights: Option<PathBuf>,
    /// With --detector fomm: the text's own key points (detected on the rendered rest
    /// text, as the paper did) or the GIF's mapped onto the text box.
    #[arg(long, value_enum, default_value_t = SourceKeypoints::Text)]
    pub source_keypoints: SourceKeypoints,
    /// With --detector fomm in relative mode: do not scale the motion by the key point
    /// hulls' areas (FOMM's adapt_movement_scale).
    #[arg(long)]
    pub no_adapt_scale: bool,
}

impl DetectorArgs {
    /// `None` for the tracker; the loaded detector for `fomm`.
    pub fn fomm(&self) -> Result<Option<imp::Fomm>> {
        match self.detector {
            DetectorKind::Tracker => {
                if self.weights.is_some() {
                    anyhow::bail!("--weights is for --detector fomm");
                }
                Ok(None)
            }
            DetectorKind::Fomm => {
                #[cfg(feature = "fomm")]
                {
                    imp::Fomm::load(self).map(Some)
                }
                #[cfg(not(feature = "fomm"))]
                {
                    bail!(
                        "this wakey was built without the FOMM detector; rebuild it with \
                         `cargo build --release -p wakey-cli --features fomm` (see docs/fomm.md)"
                    )
                }
            }
        }
    }
}

#[cfg(not(feature = "fomm"))]
pub mod imp {
    //! Without the feature the detector cannot exist; the methods keep call sites simple.
    use super::*;
    use wakey::core::KeypointTracks;
    use wakey::motion::DecodedGif;

    pub enum Fomm {}

    impl Fomm {
        pub fn tracks_json(&self, _gif: &DecodedGif) -> Result<(KeypointTracks, String)> {
            match *self {}
        }

        #[allow(clippy::too_many_arguments)]
        pub fn project(
            &self,
            _job: &wakey::Job,
            _outline: &wakey::core::Outline,
            _gif: &DecodedGif,
            _font_ref: wakey::FontRef,
            _style: wakey::StyleSettings,
            _gif_name: Option<String>,
        ) -> Result<wakey::Project> {
            match *self {}
        }
    }
}

#[cfg(feature = "fomm")]
pub mod imp {
    use anyhow::{bail, Context};
    use wakey::core::{KeypointTracks, Mode, Point};
    use wakey::motion::DecodedGif;
    use wakey::pipeline::gif_delays;
    use wakey::render::{Background, Canvas};
    use wakey::{GifRef, Project};
    use wakey_fomm::{FommDetector, NormalizeOptions, SourceRaster, INPUT_SIZE};

    use super::*;
    use crate::io::read_input;

    pub struct Fomm {
        det: FommDetector,
        source: SourceKeypoints,
        adapt_scale: bool,
    }

    impl Fomm {
        pub fn load(a: &DetectorArgs) -> Result<Self> {
            let Some(path) = &a.weights else {
                bail!(
                    "--detector fomm needs --weights kp.safetensors (convert mgif-cpk.pth.tar with \
                     scripts/fomm-to-safetensors.py; see docs/fomm.md)"
                )
            };
            let bytes = read_input(path, "FOMM weights")?;
            let det = FommDetector::from_safetensors(&bytes)
                .with_context(|| format!("cannot load the FOMM weights '{}'", path.display()))?;
            Ok(Fomm { det, source: a.source_keypoints, adapt_scale: !a.no_adapt_scale })
        }

        /// Tracks in GIF pixels, and the key point JSON with each frame's Jacobians and
        /// the detector's [-1,1] values added (FOMM's own output, for other tools).
        pub fn tracks_json(&self, gif: &DecodedGif) -> Result<(KeypointTracks, String)> {
            let kps = self.det.detect_gif(gif)?;
            let tracks = self.det.tracks_from(gif, &kps);
            let mut v: serde_json::Value = serde_json::from_str(&tracks.to_json())?;
            v["detector"] = "fomm".into();
            v["normalized"] = serde_json::to_value(kps.iter().map(|k| k.value.clone()).collect::<Vec<_>>())?;
            if kps.iter().all(|k| k.jacobian.is_some()) {
                v["jacobian"] = serde_json::to_value(kps.iter().map(|k| k.jacobian.clone()).collect::<Vec<_>>())?;
            }
            Ok((tracks, serde_json::to_string(&v)?))
        }

        /// The whole job with FOMM key points. With text source key points the motion
        /// is FOMM's `normalize_kp` (relative, or absolute) carried onto the text.
        pub fn project(
            &self,
            job: &wakey::Job,
            outline: &wakey::core::Outline,
            gif: &DecodedGif,
            font_ref: wakey::FontRef,
            style: wakey::StyleSettings,
            gif_name: Option<String>,
        ) -> Result<Project> {
            let kps = self.det.detect_gif(gif)?;
            let gif_tracks = self.det.tracks_from(gif, &kps);
            let delays = gif_delays(gif);
            let result = match self.source {
                SourceKeypoints::Layout => job.run_with_tracks(outline, &gif_tracks, &delays, None, &mut |_, _, _| {}),
                SourceKeypoints::Text => {
                    // The rest text on a square canvas (FOMM's source images are 256×256).
                    let rest = wakey::core::Animation {
                        outline: outline.clone(),
                        frames: vec![outline.points.clone()],
                        delays_ms: vec![100],
                    };
                    let n = INPUT_SIZE as u32;
                    let canvas = Canvas::fixed(n, n, &rest, 24.0);
                    let mut st = wakey::export::style_of(&style)?;
                    st.background = Background::Color([255, 255, 255, 255]);
                    let img = wakey::render::render_frame(&rest, 0, &st, &canvas)?;
                    let source = self.det.detect_rgba(&img.data, img.width, img.height)?;
                    let b = wakey::core::Outline::bounds_of(&outline.points);
                    let (p0, p1) = (canvas.to_pixel(Point::new(b.x0, b.y0)), canvas.to_pixel(Point::new(b.x1, b.y1)));
                    let raster =
                        SourceRaster { width: n, height: n, text_box: wakey::core::Rect::new(p0.x, p0.y, p1.x, p1.y) };
                    let opts = match job.params.deform.mode {
                        Mode::Relative => NormalizeOptions {
                            adapt_movement_scale: self.adapt_scale,
                            ..NormalizeOptions::relative_points()
                        },
                        Mode::Absolute => NormalizeOptions::absolute(),
                    };
                    let tracks = wakey_fomm::text_motion(&source, raster, &kps, opts)?;
                    let anchors: Vec<Point> = wakey_fomm::source_pixels(&source, raster)
                        .iter()
                        .map(|p| {
                            Point::new((p.x - canvas.offset.x) / canvas.scale, (p.y - canvas.offset.y) / canvas.scale)
                        })
                        .collect();
                    job.run_with_tracks(outline, &tracks, &delays, Some(&anchors), &mut |_, _, _| {})
                }
            }?;
            // The project keeps the GIF's key points (in its pixels), as for the tracker.
            Ok(Project::new(
                job.text.clone(),
                font_ref,
                job.params.clone(),
                style,
                GifRef { name: gif_name, width: gif.width, height: gif.height, frames: gif.frames.len() },
                &gif_tracks,
                result.animation,
            ))
        }
    }
}
