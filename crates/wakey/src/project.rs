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
    /// Rest outline and control points on every frame. The frames already include
    /// [`Project::point_offsets`].
    pub animation: Animation,
    /// Hand edits of glyph control points (the web app's refinement view), kept apart so
    /// that a re-optimisation can apply them again. Absent in older files.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub point_offsets: Vec<PointOffset>,
}

/// A hand edit: control point `point` of the animation's outline moves by (dx, dy) on
/// frame `frame`, on top of the optimisation's result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointOffset {
    pub frame: usize,
    pub point: usize,
    pub dx: f64,
    pub dy: f64,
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
            point_offsets: Vec::new(),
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
        crate::pipeline::check_point_offsets(&p.animation, &p.point_offsets)?;
        Ok(p)
    }

    /// The key point tracks stored in the project.
    pub fn tracks(&self) -> Result<KeypointTracks, Error> {
        let json = serde_json::to_string(&self.keypoints).expect("serialises");
        Ok(KeypointTracks::from_json(&json, Some((self.gif.width, self.gif.height)))?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::apply_point_offsets;
    use wakey_core::{Contour, Outline, Point, Verb};

    fn project() -> Project {
        let outline = Outline {
            points: vec![Point::new(0.0, 0.0), Point::new(10.0, 0.0), Point::new(0.0, 10.0)],
            contours: vec![Contour {
                part: 0,
                verbs: vec![Verb::Move, Verb::Line, Verb::Line, Verb::Close],
                first_point: 0,
                point_count: 3,
            }],
            parts: vec![wakey_core::Part { text: "A".into(), ..Default::default() }],
            layout_box: kurbo_rect(),
        };
        let frames = vec![outline.points.clone(), outline.points.clone()];
        let tracks = KeypointTracks {
            width: 20,
            height: 20,
            frames: vec![vec![Point::new(5.0, 5.0)], vec![Point::new(6.0, 5.0)]],
            confidence: None,
            subject: None,
        };
        let anim = Animation { outline, frames, delays_ms: vec![100, 100] };
        Project::new(
            TextSettings::default(),
            FontRef { family: "Inter".into(), source: "bundled:inter".into() },
            Params::default(),
            StyleSettings::default(),
            GifRef::default(),
            &tracks,
            anim,
        )
    }

    fn kurbo_rect() -> wakey_core::Rect {
        wakey_core::Rect::new(0.0, 0.0, 10.0, 10.0)
    }

    #[test]
    fn old_files_load_and_offsets_round_trip() {
        let mut p = project();
        let old = p.to_json();
        assert!(!old.contains("point_offsets"), "no field when there are no edits");
        assert_eq!(Project::from_json(&old).unwrap().point_offsets, vec![]);
        let edits = vec![PointOffset { frame: 1, point: 2, dx: 3.0, dy: -4.0 }];
        apply_point_offsets(&mut p.animation, &edits).unwrap();
        p.point_offsets = edits.clone();
        assert_eq!(p.animation.frames[1][2], Point::new(3.0, 6.0));
        assert_eq!(p.animation.frames[0][2], Point::new(0.0, 10.0), "other frames untouched");
        let back = Project::from_json(&p.to_json()).unwrap();
        assert_eq!(back.point_offsets, edits);
    }

    #[test]
    fn bad_offsets_are_refused_whole() {
        let mut p = project();
        let before = p.animation.clone();
        let bad = [
            PointOffset { frame: 0, point: 0, dx: 1.0, dy: 1.0 },
            PointOffset { frame: 5, point: 0, dx: 1.0, dy: 1.0 },
        ];
        assert!(apply_point_offsets(&mut p.animation, &bad).unwrap_err().to_string().contains("frame"));
        assert_eq!(p.animation, before, "nothing half applied");
        let nan = [PointOffset { frame: 0, point: 0, dx: f64::NAN, dy: 0.0 }];
        assert!(apply_point_offsets(&mut p.animation, &nan).is_err());
        p.point_offsets = vec![PointOffset { frame: 0, point: 3, dx: 0.0, dy: 0.0 }];
        assert!(Project::from_json(&p.to_json()).unwrap_err().to_string().contains("point"));
    }
}
