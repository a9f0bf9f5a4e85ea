//! The key point detector a job asks for: the built-in tracker, or FOMM's detector when
//! the server was started with `--fomm-weights` (and built with the `fomm` feature).

use serde::{Deserialize, Serialize};

use crate::error::{ApiError, ApiResult};

/// `detector` in a track or generate request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Detector {
    /// The built-in model-free tracker (the default).
    #[default]
    Tracker,
    /// FOMM's key point detector; needs `--fomm-weights`.
    Fomm,
}

/// The 422 error for a FOMM request on a server started without FOMM weights.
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

    use super::{ApiError, ApiResult};
    use wakey::core::{KeypointTracks, Outline, Point};
    use wakey::motion::DecodedGif;

    /// Cannot exist without the feature; the methods keep call sites simple.
    pub enum Fomm {}

    impl Fomm {
        /// Always an error: this build has no FOMM detector.
        pub fn load(_path: &Path) -> ApiResult<Fomm> {
            Err(ApiError::invalid(
                "this wakey was built without the FOMM detector; rebuild it with \
                 `cargo build --release -p wakey-cli --features fomm` (see docs/fomm.md)",
            ))
        }
    }

    impl wakey::TextMotion for Fomm {
        fn driving(&self, _gif: &DecodedGif) -> Result<KeypointTracks, wakey::Error> {
            match *self {}
        }
        fn text_motion(
            &self,
            _outline: &Outline,
            _gif: &DecodedGif,
            _driving: &KeypointTracks,
            _settings: &wakey::Settings,
        ) -> Result<Option<(KeypointTracks, Vec<Point>)>, wakey::Error> {
            match *self {}
        }
    }
}

#[cfg(feature = "fomm")]
mod on {
    use std::path::Path;

    use super::{ApiError, ApiResult};
    pub use wakey::fomm::Fomm;

    /// Loads the weights; the text's own key points are detected (the CLI's
    /// `--source-keypoints text`) with the motion scaled by the hulls' areas.
    pub fn load(path: &Path) -> ApiResult<Fomm> {
        let bytes = std::fs::read(path)
            .map_err(|e| ApiError::invalid(format!("cannot read the FOMM weights '{}': {e}", path.display())))?;
        Fomm::from_safetensors(&bytes)
            .map_err(|e| ApiError::invalid(format!("cannot load the FOMM weights '{}': {e}", path.display())))
    }
}

/// Loads FOMM weights (an error without the `fomm` feature).
pub fn load(path: &std::path::Path) -> ApiResult<Fomm> {
    #[cfg(feature = "fomm")]
    return on::load(path);
    #[cfg(not(feature = "fomm"))]
    return Fomm::load(path);
}
