//! The animation model: one outline topology, deformed positions per frame, and timing.

use kurbo::{Point, Rect};
use serde::{Deserialize, Serialize};

use crate::Outline;

/// Kinetic typography as data: the rest outline and its control points on every frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Animation {
    /// The rest outline: topology, parts and rest control points.
    pub outline: Outline,
    /// `frames[f][j]`: control point j on frame f, in the outline's units.
    pub frames: Vec<Vec<Point>>,
    /// Delay of each frame in milliseconds.
    pub delays_ms: Vec<u32>,
}

impl Animation {
    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// The box that holds the control polygons of every frame. Curves lie inside
    /// their control polygon, so this box contains everything that is drawn.
    pub fn bounds(&self) -> Rect {
        let mut r = Outline::bounds_of(&self.outline.points);
        for f in &self.frames {
            r = r.union(Outline::bounds_of(f));
        }
        r
    }

    /// Total duration in milliseconds.
    pub fn duration_ms(&self) -> u64 {
        self.delays_ms.iter().map(|&d| d as u64).sum()
    }
}
