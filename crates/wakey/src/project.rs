//! The project file: everything needed to reopen, edit and re-render an animation.

use serde::{Deserialize, Serialize};
use wakey_core::keypoints::KeypointFile;
use wakey_core::{Animation, KeypointTracks};

use crate::pipeline::{Error, Params, TextSettings};

/// The `format` field of every project file.
pub const PROJECT_FORMAT: &str = "wakey-project";
/// The newest project version this build reads and the one it writes.
pub const PROJECT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Project {
    pub format: String,
    pub version: u32,
    pub text: TextSettings,
    pub font: FontRef,
    pub params: Params,
    pub style: StyleSettings,
    pub gif: GifRef,
    /// The key points that drove the animation, in GIF pixels.
    pub keypoints: KeypointFile,
    /// Rest outline and control points on every frame.
    pub animation: Animation,
}

/// Which font set the text: its family name and where it came from
/// (`bundled:<name>`, `system:<family>` or a file name).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FontRef {
    pub family: String,
    pub source: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StyleSettings {
    /// Text colour, CSS syntax.
    pub color: String,
    /// Background colour, CSS syntax, or `transparent`.
    pub background: String,
    /// Margin around the animation, in pixels.
    pub margin: f64,
}

impl Default for StyleSettings {
    fn default() -> Self {
        StyleSettings { color: "#1d1d1f".into(), background: "#ffffff".into(), margin: 16.0 }
    }
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GifRef {
    pub name: Option<String>,
    pub width: u32,
    pub height: u32,
    pub frames: usize,
}

impl Project {
    pub fn new(
        text: TextSettings,
        font: FontRef,
        params: Params,
        style: StyleSettings,
        gif: GifRef,
        tracks: &KeypointTracks,
        animation: Animation,
    ) -> Self {
        let keypoints: KeypointFile =
            serde_json::from_str(&tracks.to_json()).expect("key point JSON round-trips");
        Project {
            format: PROJECT_FORMAT.into(),
            version: PROJECT_VERSION,
            text,
            font,
            params,
            style,
            gif,
            keypoints,
            animation,
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("project serialises")
    }

    /// Reads a project file, refusing other files and newer versions with a clear message.
    pub fn from_json(text: &str) -> Result<Self, Error> {
        #[derive(Deserialize)]
        struct Header {
            format: Option<String>,
            version: Option<u32>,
        }
        let head: Header = serde_json::from_str(text)
            .map_err(|e| Error::Invalid(format!("not a Wakey project (invalid JSON: {e})")))?;
        if head.format.as_deref() != Some(PROJECT_FORMAT) {
            return Err(Error::Invalid("not a Wakey project: its \"format\" is not \"wakey-project\"".into()));
        }
        match head.version {
            Some(v) if v > PROJECT_VERSION => {
                return Err(Error::Invalid(format!(
                    "this project was saved by a newer Wakey (project version {v}); this build reads up to version {PROJECT_VERSION}"
                )))
            }
            None | Some(0) => return Err(Error::Invalid("the project has no valid \"version\"".into())),
            _ => {}
        }
        let p: Project = serde_json::from_str(text).map_err(|e| Error::Invalid(format!("the project file is damaged: {e}")))?;
        p.animation.outline.validate()?;
        let m = p.animation.outline.len();
        if p.animation.frames.iter().any(|f| f.len() != m) {
            return Err(Error::Invalid("the project's frames do not all have the outline's control points".into()));
        }
        if p.animation.delays_ms.len() != p.animation.frames.len() {
            return Err(Error::Invalid("the project has a different number of delays and frames".into()));
        }
        if p.animation.frames.iter().flatten().any(|q| !q.x.is_finite() || !q.y.is_finite()) {
            return Err(Error::Invalid("the project has a control point that is not a finite number".into()));
        }
        Ok(p)
    }

    /// The key point tracks stored in the project.
    pub fn tracks(&self) -> Result<KeypointTracks, Error> {
        let json = serde_json::to_string(&self.keypoints).expect("serialises");
        Ok(KeypointTracks::from_json(&json, Some((self.gif.width, self.gif.height)))?)
    }
}
