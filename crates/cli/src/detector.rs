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
                    imp::load(self).map(Some)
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
    //! Without the feature the detector cannot exist; the functions keep call sites simple.
    pub enum Fomm {}
}

/// The detector as the pipeline's motion source.
#[cfg(not(feature = "fomm"))]
pub fn as_motion(f: &imp::Fomm) -> &dyn wakey::TextMotion {
    match *f {}
}

/// Tracks of the GIF, and their JSON.
#[cfg(not(feature = "fomm"))]
pub fn tracks_json(f: &imp::Fomm, _gif: &wakey::motion::DecodedGif) -> Result<(wakey::core::KeypointTracks, String)> {
    match *f {}
}

#[cfg(feature = "fomm")]
pub mod imp {
    use anyhow::{bail, Context};

    use super::{DetectorArgs, Result, SourceKeypoints};
    use crate::inputs::read_input;

    pub use wakey::fomm::Fomm;

    pub fn load(a: &DetectorArgs) -> Result<Fomm> {
        let Some(path) = &a.weights else {
            bail!(
                "--detector fomm needs --weights kp.safetensors (convert mgif-cpk.pth.tar with \
                 scripts/fomm-to-safetensors.py; see docs/fomm.md)"
            )
        };
        let bytes = read_input(path, "FOMM weights")?;
        let mut f = Fomm::from_safetensors(&bytes)
            .with_context(|| format!("cannot load the FOMM weights '{}'", path.display()))?;
        f.text_keypoints = a.source_keypoints == SourceKeypoints::Text;
        f.adapt_scale = !a.no_adapt_scale;
        Ok(f)
    }
}

/// The detector as the pipeline's motion source.
#[cfg(feature = "fomm")]
pub fn as_motion(f: &imp::Fomm) -> &dyn wakey::TextMotion {
    f
}

/// Tracks in GIF pixels, and the key point JSON with each frame's Jacobians and the
/// detector's [-1,1] values added (FOMM's own output, for other tools).
#[cfg(feature = "fomm")]
pub fn tracks_json(f: &imp::Fomm, gif: &wakey::motion::DecodedGif) -> Result<(wakey::core::KeypointTracks, String)> {
    let kps = f.detector.detect_gif(gif)?;
    let tracks = f.detector.tracks_from(gif, &kps);
    let mut v = serde_json::to_value(tracks.to_file())?;
    v["detector"] = "fomm".into();
    v["normalized"] = serde_json::to_value(kps.iter().map(|k| k.value.clone()).collect::<Vec<_>>())?;
    if kps.iter().all(|k| k.jacobian.is_some()) {
        v["jacobian"] = serde_json::to_value(kps.iter().map(|k| k.jacobian.clone()).collect::<Vec<_>>())?;
    }
    Ok((tracks, serde_json::to_string(&v)?))
}
