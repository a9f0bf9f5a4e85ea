//! Vector outlines as a flat list of control points plus the commands that join them.
//!
//! Deformation moves points and never touches commands, so quadratic and cubic segments
//! stay what they are and every frame shares one topology.

use kurbo::{BezPath, Point, Rect};
use serde::{Deserialize, Serialize};

/// A path command. Each consumes the next points of its contour in order:
/// `Move` and `Line` one, `Quad` two (control, end), `Cubic` three.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verb {
    Move,
    Line,
    Quad,
    Cubic,
    Close,
}

impl Verb {
    /// How many points the command consumes.
    pub fn arity(self) -> usize {
        match self {
            Verb::Move | Verb::Line => 1,
            Verb::Quad => 2,
            Verb::Cubic => 3,
            Verb::Close => 0,
        }
    }
}

/// One closed (or open) contour: a run of verbs and the points they consume.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contour {
    /// Index of the [`Part`] (glyph or SVG path) this contour belongs to.
    pub part: u32,
    pub verbs: Vec<Verb>,
    /// First point of this contour in [`Outline::points`].
    pub first_point: u32,
    /// Number of points this contour consumes.
    pub point_count: u32,
}

/// A unit that is filled as one: a glyph of the text, or a path of an SVG.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// The text this glyph shows (its cluster), empty for non-text shapes.
    pub text: String,
    /// Byte offset of the cluster in the input text.
    pub cluster: u32,
    /// Line number, from 0.
    pub line: u32,
    /// Glyph id in its font, when a glyph.
    pub glyph_id: Option<u16>,
    /// Fill colour as RGBA, or `None` for the animation's default colour.
    pub fill: Option<[u8; 4]>,
}

/// Control points and topology of a whole text (or shape), in output units:
/// x right, y down, origin at the top left of the layout box.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Outline {
    pub points: Vec<Point>,
    pub contours: Vec<Contour>,
    pub parts: Vec<Part>,
    /// The layout box: the advance box of the shaped text (ascender to descender).
    pub layout_box: Rect,
}

impl Outline {
    /// Number of control points M.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The part (glyph) each point belongs to.
    pub fn point_parts(&self) -> Vec<u32> {
        let mut out = vec![0; self.points.len()];
        for c in &self.contours {
            let s = c.first_point as usize;
            out[s..s + c.point_count as usize].fill(c.part);
        }
        out
    }

    /// The contour each point belongs to.
    pub fn point_contours(&self) -> Vec<u32> {
        let mut out = vec![0; self.points.len()];
        for (i, c) in self.contours.iter().enumerate() {
            let s = c.first_point as usize;
            out[s..s + c.point_count as usize].fill(i as u32);
        }
        out
    }

    /// Tight bounding box of the given positions (the control polygon's box, which
    /// contains the curves).
    pub fn bounds_of(points: &[Point]) -> Rect {
        let mut it = points.iter();
        let Some(first) = it.next() else {
            return Rect::ZERO;
        };
        let mut r = Rect::from_points(*first, *first);
        for p in it {
            r = r.union_pt(*p);
        }
        r
    }

    /// Checks that every contour's verbs consume exactly its points and that indices
    /// are in range.
    pub fn validate(&self) -> Result<(), crate::CoreError> {
        let err = |m: String| Err(crate::CoreError::InvalidOutline(m));
        for (i, c) in self.contours.iter().enumerate() {
            let need: usize = c.verbs.iter().map(|v| v.arity()).sum();
            if need != c.point_count as usize {
                return err(format!("contour {i} has {} points but its verbs need {need}", c.point_count));
            }
            if c.first_point as usize + c.point_count as usize > self.points.len() {
                return err(format!("contour {i} runs past the point list"));
            }
            if c.part as usize >= self.parts.len() {
                return err(format!("contour {i} names part {} of {}", c.part, self.parts.len()));
            }
            if c.verbs.first().is_some_and(|v| *v != Verb::Move) {
                return err(format!("contour {i} does not start with a move"));
            }
        }
        if self.points.iter().any(|p| !p.x.is_finite() || !p.y.is_finite()) {
            return err("a control point is not finite".into());
        }
        Ok(())
    }

    /// The path of one contour with the given point positions (same length as `points`).
    pub fn contour_path(&self, contour: usize, positions: &[Point]) -> BezPath {
        let c = &self.contours[contour];
        let mut path = BezPath::new();
        let mut k = c.first_point as usize;
        for v in &c.verbs {
            match v {
                Verb::Move => path.move_to(positions[k]),
                Verb::Line => path.line_to(positions[k]),
                Verb::Quad => path.quad_to(positions[k], positions[k + 1]),
                Verb::Cubic => path.curve_to(positions[k], positions[k + 1], positions[k + 2]),
                Verb::Close => path.close_path(),
            }
            k += v.arity();
        }
        path
    }

    /// The path of one part (all its contours) with the given positions.
    pub fn part_path(&self, part: usize, positions: &[Point]) -> BezPath {
        let mut path = BezPath::new();
        for (i, c) in self.contours.iter().enumerate() {
            if c.part as usize == part {
                path.extend(self.contour_path(i, positions));
            }
        }
        path
    }

    /// The whole outline as one path with the given positions.
    pub fn path(&self, positions: &[Point]) -> BezPath {
        let mut path = BezPath::new();
        for i in 0..self.contours.len() {
            path.extend(self.contour_path(i, positions));
        }
        path
    }

    /// Moves every point by `d`, layout box included.
    pub fn translate(&mut self, d: kurbo::Vec2) {
        for p in &mut self.points {
            *p += d;
        }
        self.layout_box = self.layout_box + d;
    }
}
