//! The project file: everything needed to reopen, edit and re-render an animation.

use serde::{Deserialize, Serialize};
use wakey_core::keypoints::KeypointFile;
use wakey_core::{Animation, KeypointTracks};

use crate::error::Error;
pub use crate::settings::StyleSettings;
use crate::settings::{Params, Settings, TextSettings};

/// The `format` field of every project file.
pub const PROJECT_FORMAT: &str = "wakey-project";
/// The newest project version this build reads and the one it writes.
pub const PROJECT_VERSION: u32 = 1;

/// A project file (JSON, `format: "wakey-project"`): the settings, the font, the GIF's
/// reference, the key points and every frame; [`Project::from_json`] reads one back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Project {
    /// Always [`PROJECT_FORMAT`].
    pub format: String,
    /// The project version, [`PROJECT_VERSION`] when written by this build.
    pub version: u32,
    /// How the text is set (for a word cloud, its placed words).
    pub text: TextSettings,
    /// The font, or `svg:<name>` for an SVG's paths.
    pub font: FontRef,
    /// Tracker and deformation parameters.
    pub params: Params,
    /// Colours and margin.
    pub style: StyleSettings,
    /// The driving GIF.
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
    /// The frame (0-based).
    pub frame: usize,
    /// The control point of the outline.
    pub point: usize,
    /// Horizontal offset, in outline units.
    pub dx: f64,
    /// Vertical offset, in outline units.
    pub dy: f64,
}

/// Which font set the text: its family name and where it came from
/// (`bundled:<name>`, `system:<family>` or a file name).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FontRef {
    /// The family name the font gives itself ("Inter"); empty for an SVG.
    pub family: String,
    /// `bundled:<name>`, `system:<family>`, `file:<name>`, `upload:<id>` or `svg:<name>`.
    pub source: String,
}

/// The driving GIF a project was made with: its name and size (not its pixels).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GifRef {
    /// Its file name, if it had one.
    pub name: Option<String>,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Number of frames.
    pub frames: usize,
}

impl GifRef {
    /// The reference to a decoded GIF, with its file name if it has one.
    pub fn of(gif: &wakey_motion::DecodedGif, name: Option<String>) -> GifRef {
        GifRef { name, width: gif.width, height: gif.height, frames: gif.frames.len() }
    }
}

impl FontRef {
    /// A bundled font by its name (`inter`, `akronim`, `noto-sans`).
    pub fn bundled(name: &str, family: String) -> FontRef {
        FontRef { family, source: format!("bundled:{name}") }
    }

    /// An SVG's paths in place of a font: `svg:<file name>`.
    pub fn svg(name: &str) -> FontRef {
        FontRef { family: String::new(), source: format!("svg:{name}") }
    }
}

/// Levels of a project file written indented (down to each frame; a frame is one line).
const INDENTED_LEVELS: usize = 3;

impl Project {
    /// A project from the settings, the source's reference, the GIF and what the
    /// pipeline made of them ([`crate::generate`] builds it for you).
    pub fn new(settings: &Settings, font: FontRef, gif: GifRef, tracks: &KeypointTracks, animation: Animation) -> Self {
        Project {
            format: PROJECT_FORMAT.into(),
            version: PROJECT_VERSION,
            text: settings.text.clone(),
            font,
            params: settings.params.clone(),
            style: settings.style.clone(),
            gif,
            keypoints: tracks.to_file(),
            animation,
            point_offsets: Vec::new(),
        }
    }

    /// The settings the project was made with.
    pub fn settings(&self) -> Settings {
        Settings {
            text: self.text.clone(),
            params: self.params.clone(),
            style: self.style.clone(),
            output: Default::default(),
        }
    }

    /// The project file: JSON indented down to each frame, with one line a frame (a word
    /// cloud's frames hold millions of control points, which at one line a coordinate made
    /// files of hundreds of megabytes).
    pub fn to_json(&self) -> String {
        // About 47 bytes a control point (`{"x":1234.5678901234567,"y":…},`), plus the settings.
        let points = self.animation.outline.len() * (self.animation.frames.len() + 1);
        crate::json::to_string_shallow(self, INDENTED_LEVELS, 64 * 1024 + points * 50)
    }

    /// [`Project::to_json`] written to `w` as it is made, 64 KB at a time: the same bytes,
    /// without the whole file in memory.
    pub fn write_json<W: std::io::Write>(&self, w: W) -> std::io::Result<()> {
        crate::json::to_writer_shallow(self, INDENTED_LEVELS, w)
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
        let p: Project =
            serde_json::from_str(text).map_err(|e| Error::Invalid(format!("the project file is damaged: {e}")))?;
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
        check_point_offsets(&p.animation, &p.point_offsets)?;
        Ok(p)
    }

    /// The key point tracks stored in the project.
    pub fn tracks(&self) -> Result<KeypointTracks, Error> {
        Ok(KeypointTracks::from_file(self.keypoints.clone(), Some((self.gif.width, self.gif.height)))?)
    }
}

/// Checks hand edits against an animation: frame and point in range, finite offsets.
pub fn check_point_offsets(anim: &Animation, offsets: &[PointOffset]) -> Result<(), Error> {
    let m = anim.outline.len();
    for o in offsets {
        if o.frame >= anim.frames.len() {
            return Err(Error::Invalid(format!(
                "a control point edit is on frame {} but the animation has {} frames",
                o.frame,
                anim.frames.len()
            )));
        }
        if o.point >= m {
            return Err(Error::Invalid(format!(
                "a control point edit moves point {} but the outline has {m} points (the text or densification changed?)",
                o.point
            )));
        }
        if !(o.dx.is_finite() && o.dy.is_finite() && o.dx.abs() <= 1e5 && o.dy.abs() <= 1e5) {
            return Err(Error::Invalid("a control point edit is not a finite offset within ±100000".into()));
        }
    }
    Ok(())
}

/// Adds hand edits of glyph control points after the optimisation. All or nothing: on
/// an error the animation is unchanged.
pub fn apply_point_offsets(anim: &mut Animation, offsets: &[PointOffset]) -> Result<(), Error> {
    check_point_offsets(anim, offsets)?;
    for o in offsets {
        let p = &mut anim.frames[o.frame][o.point];
        p.x += o.dx;
        p.y += o.dy;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
        Project::new(&Settings::default(), FontRef::bundled("inter", "Inter".into()), GifRef::default(), &tracks, anim)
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
    fn the_streamed_file_is_the_same_file() {
        let p = project();
        let mut streamed = Vec::new();
        p.write_json(&mut streamed).unwrap();
        assert!(!streamed.is_empty());
        assert_eq!(String::from_utf8(streamed).unwrap(), p.to_json());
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
