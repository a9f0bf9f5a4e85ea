//! Motion key point tracks: N points on each of F frames, in pixels of the driving GIF.

use kurbo::{Point, Rect};
use serde::{Deserialize, Serialize};

use crate::error::KeypointError;
use crate::CoreError;

/// Key point tracks of a driving GIF. x right, y down, origin top left, in GIF pixels.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct KeypointTracks {
    /// Width of the GIF the key points are in, in pixels.
    pub width: u32,
    /// Height of the GIF, in pixels.
    pub height: u32,
    /// `frames[f][i]`: key point i on frame f.
    pub frames: Vec<Vec<Point>>,
    /// `confidence[f][i]` in [0, 1], when the source gives one.
    pub confidence: Option<Vec<Vec<f32>>>,
    /// Box of the character on the reference frame, when known (the tracker's
    /// foreground). Alignment maps this box onto the text; without it, a padded box
    /// around the key points stands in.
    pub subject: Option<Rect>,
}

/// The key point JSON layout shared by the CLI, the web app and the tests.
/// Extra fields (as in FOMM reference files) are ignored on reading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeypointFile {
    /// Width of the GIF, in pixels, when the file says.
    pub width: Option<u32>,
    /// Height of the GIF, in pixels, when the file says.
    pub height: Option<u32>,
    /// Number of frames, when the file says (checked against `keypoints`).
    pub frames: Option<usize>,
    /// `keypoints[f][i]`: key point i on frame f as `[x, y]` in GIF pixels.
    pub keypoints: Vec<Vec<[f64; 2]>>,
    /// `confidence[f][i]` in [0, 1], when the source gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confidence: Option<Vec<Vec<f32>>>,
    /// The character's box on the reference frame as `[x0, y0, x1, y1]`, when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subject: Option<[f64; 4]>,
}

impl KeypointTracks {
    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// Number of key points per frame (N).
    pub fn count(&self) -> usize {
        self.frames.first().map_or(0, |f| f.len())
    }

    /// Checks shape and values: at least one frame, the same N ≥ 1 on every frame,
    /// finite coordinates, confidence of matching shape in [0, 1].
    pub fn validate(&self) -> Result<(), CoreError> {
        let err = |e: KeypointError| Err(CoreError::InvalidKeypoints(e));
        if self.frames.is_empty() {
            return err(KeypointError::NoFrames);
        }
        let n = self.count();
        if n == 0 {
            return err(KeypointError::NoKeypoints);
        }
        for (f, kps) in self.frames.iter().enumerate() {
            if kps.len() != n {
                return err(KeypointError::Ragged { frame: f, got: kps.len(), expected: n });
            }
            if let Some((i, _)) = kps.iter().enumerate().find(|(_, p)| !p.x.is_finite() || !p.y.is_finite()) {
                return err(KeypointError::NotFinite { point: i, frame: f });
            }
        }
        if let Some(conf) = &self.confidence {
            if conf.len() != self.frames.len() || conf.iter().any(|c| c.len() != n) {
                return err(KeypointError::ConfidenceShape);
            }
            if conf.iter().flatten().any(|c| !(0.0..=1.0).contains(c)) {
                return err(KeypointError::ConfidenceRange);
            }
        }
        Ok(())
    }

    /// Parses the key point JSON layout. `fallback_size` gives width and height when
    /// the file has none (FOMM reference files are in 256×256 pixels).
    pub fn from_json(text: &str, fallback_size: Option<(u32, u32)>) -> Result<Self, CoreError> {
        let file: KeypointFile = serde_json::from_str(text).map_err(|e| {
            let (line, column) = (e.line(), e.column());
            CoreError::InvalidKeypoints(KeypointError::Json { message: e.to_string(), line, column })
        })?;
        Self::from_file(file, fallback_size)
    }

    /// Tracks from a parsed key point file, checked ([`KeypointTracks::from_json`]
    /// without the text).
    pub fn from_file(file: KeypointFile, fallback_size: Option<(u32, u32)>) -> Result<Self, CoreError> {
        let (w, h) = match (file.width, file.height, fallback_size) {
            (Some(w), Some(h), _) => (w, h),
            (_, _, Some(s)) => s,
            _ => (256, 256),
        };
        if let Some(f) = file.frames {
            if f != file.keypoints.len() {
                return Err(CoreError::InvalidKeypoints(KeypointError::FramesField {
                    declared: f,
                    found: file.keypoints.len(),
                }));
            }
        }
        let tracks = KeypointTracks {
            width: w,
            height: h,
            frames: file.keypoints.iter().map(|f| f.iter().map(|p| Point::new(p[0], p[1])).collect()).collect(),
            confidence: file.confidence,
            subject: file.subject.map(|b| Rect::new(b[0], b[1], b[2], b[3])),
        };
        tracks.validate()?;
        Ok(tracks)
    }

    /// Writes the key point JSON layout.
    pub fn to_json(&self) -> String {
        serde_json::to_string(&self.to_file()).expect("key point JSON serialises")
    }

    /// The key point file layout (coordinates rounded to 0.001 px, as written).
    pub fn to_file(&self) -> KeypointFile {
        KeypointFile {
            width: Some(self.width),
            height: Some(self.height),
            frames: Some(self.frames.len()),
            keypoints: self.frames.iter().map(|f| f.iter().map(|p| [round3(p.x), round3(p.y)]).collect()).collect(),
            confidence: self.confidence.clone(),
            subject: self.subject.map(|r| [r.x0, r.y0, r.x1, r.y1]),
        }
    }

    /// The reference box for alignment: the subject box, or the key points' box on
    /// frame 1 padded by 15% (never degenerate).
    pub fn reference_box(&self) -> Rect {
        if let Some(s) = self.subject {
            if s.width() > 1.0 && s.height() > 1.0 {
                return s;
            }
        }
        let b = crate::Outline::bounds_of(&self.frames[0]);
        let pad_x = (b.width() * 0.15).max(8.0);
        let pad_y = (b.height() * 0.15).max(8.0);
        b.inflate(pad_x, pad_y)
    }
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}
