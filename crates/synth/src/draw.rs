//! The character: a warped unit blob with eyes, mouth, arms and feet.

use kurbo::{BezPath, Ellipse, PathEl, Point, Shape, Vec2};
use tiny_skia::{Color, FillRule, LineCap, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// Body points whose true positions [`truth`] reports, in this order.
pub const TRUTH_NAMES: [&str; 8] =
    ["body_centre", "head_top", "left_hand", "right_hand", "left_foot", "right_foot", "left_eye", "right_eye"];

const BODY: [u8; 3] = [255, 136, 82];
const BODY_LIGHT: [u8; 3] = [255, 178, 130];
const INK: [u8; 3] = [52, 34, 48];
const CHEEK: [u8; 3] = [255, 92, 110];
const MOUTH: [u8; 3] = [150, 30, 50];

/// Everything that varies between frames. Lengths are in pixels, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Body centre.
    pub centre: Point,
    /// Body radius at `scale` 1.
    pub radius: f64,
    /// Uniform scale of the whole character.
    pub scale: f64,
    /// Width factor; the height is divided by it, so area is kept (1 = neutral).
    pub squash: f64,
    /// Rotation of the body about its centre (positive = clockwise on screen).
    pub tilt: f64,
    /// Sideways shift of the top of the head, in body radii (the bottom stays put).
    pub bend: f64,
    /// Left arm's angle from hanging straight down, positive = raised outward.
    pub left_arm: f64,
    /// Right arm's angle from hanging straight down, positive = raised outward.
    pub right_arm: f64,
    /// Left foot's lift, in body radii (positive = up).
    pub left_foot_lift: f64,
    /// Right foot's lift, in body radii (positive = up).
    pub right_foot_lift: f64,
    /// Pupil offset as a fraction of its range, each in -1..=1.
    pub look: Vec2,
    /// 0 = eyes open, 1 = closed.
    pub blink: f64,
    /// 0 = closed smile, 1 = wide open.
    pub mouth_open: f64,
    /// Y of the ground the shadow lies on.
    pub ground: f64,
}

impl Pose {
    /// Standing still, centred on a 256×256 frame.
    pub fn neutral() -> Pose {
        Pose {
            centre: Point::new(128.0, 226.0 - 60.0 - 8.0),
            radius: 60.0,
            scale: 1.0,
            squash: 1.0,
            tilt: 0.0,
            bend: 0.0,
            left_arm: 0.55,
            right_arm: 0.55,
            left_foot_lift: 0.0,
            right_foot_lift: 0.0,
            look: Vec2::ZERO,
            blink: 0.0,
            mouth_open: 0.2,
            ground: 226.0,
        }
    }

    /// Body radius in pixels.
    fn r(&self) -> f64 {
        self.radius * self.scale
    }

    /// The body warp: unit body coordinates (v = -1 at the top, +1 at the bottom) to pixels.
    fn warp(&self, p: Point) -> Point {
        let (u, v) = (p.x, p.y);
        let top = (1.0 - v) / 2.0;
        let x = u * self.squash + self.bend * top * top;
        let y = v / self.squash;
        let (s, c) = self.tilt.sin_cos();
        let r = self.r();
        Point::new(self.centre.x + r * (c * x - s * y), self.centre.y + r * (s * x + c * y))
    }

    /// Where arm `side` (-1 left, +1 right) joins the body.
    fn shoulder(&self, side: f64) -> Point {
        self.warp(Point::new(0.84 * side, 0.0))
    }

    fn hand(&self, side: f64) -> Point {
        let angle = if side < 0.0 { self.left_arm } else { self.right_arm };
        // Arms hang in screen space and turn with the body: `warp` turns by +tilt
        // clockwise, and (sin a, cos a) turns clockwise as a falls, so tilt is subtracted.
        let a = angle * side - self.tilt;
        let len = 0.72 * self.r();
        self.shoulder(side) + Vec2::new(a.sin(), a.cos()) * len
    }

    fn foot(&self, side: f64) -> Point {
        let lift = if side < 0.0 { self.left_foot_lift } else { self.right_foot_lift };
        self.warp(Point::new(0.42 * side, 0.98)) - Vec2::new(0.0, lift * self.r())
    }

    fn eye(&self, side: f64) -> Point {
        self.warp(Point::new(0.34 * side, -0.22))
    }
}

/// The body: a unit circle, a little wider at the bottom, then warped.
fn body_path(pose: &Pose) -> BezPath {
    map_path(&Ellipse::new(Point::ZERO, Vec2::new(1.0, 1.0), 0.0).to_path(1e-3), |p| {
        pose.warp(Point::new(p.x * (1.0 + 0.07 * p.y), p.y))
    })
}

/// Which of [`TRUTH_NAMES`] can be seen: the feet are drawn behind the body, so a foot
/// lifted behind it is hidden (its centre is inside the body). The rest are always seen.
pub fn visible(pose: &Pose) -> Vec<bool> {
    let body = body_path(pose);
    let t = truth(pose);
    TRUTH_NAMES
        .iter()
        .zip(&t)
        .map(|(name, &(x, y))| !(name.ends_with("_foot") && body.contains(Point::new(x, y))))
        .collect()
}

/// The true positions of [`TRUTH_NAMES`] for a pose.
pub fn truth(pose: &Pose) -> Vec<(f64, f64)> {
    [
        pose.warp(Point::ZERO),
        pose.warp(Point::new(0.0, -1.0)),
        pose.hand(-1.0),
        pose.hand(1.0),
        pose.foot(-1.0),
        pose.foot(1.0),
        pose.eye(-1.0),
        pose.eye(1.0),
    ]
    .iter()
    .map(|p| (p.x, p.y))
    .collect()
}

/// Draws the pose on white, `width`×`height`, as straight RGBA8.
pub fn draw(pose: &Pose, width: u32, height: u32) -> Vec<u8> {
    let Some(mut pm) = Pixmap::new(width.max(1), height.max(1)) else {
        return Vec::new();
    };
    pm.fill(Color::WHITE);
    let r = pose.r();
    let ink_w = (0.065 * r) as f32;

    // Shadow: shrinks and fades as the body rises.
    let height_above = (pose.ground - (pose.centre.y + r / pose.squash)).max(0.0);
    let k = 1.0 / (1.0 + height_above / (1.5 * r));
    let shadow = Ellipse::new(
        Point::new(pose.centre.x, pose.ground + 0.04 * r),
        Vec2::new(0.9 * r * pose.squash * k, 0.13 * r * k),
        0.0,
    );
    fill(&mut pm, &shadow.to_path(0.1), [60, 40, 60], (0.22 * k) as f32);

    // Arms and feet behind the body, so the joints are hidden.
    for side in [-1.0, 1.0] {
        let (s, h) = (pose.shoulder(side), pose.hand(side));
        // A slight bend at the elbow reads as an arm rather than a stick.
        let mid = s.midpoint(h) + (h - s).turn_90().normalize() * (0.08 * r * side);
        let mut arm = BezPath::new();
        arm.move_to(s);
        arm.quad_to(mid, h);
        stroke(&mut pm, &arm, INK, (0.26 * r) as f32 + 2.0 * ink_w);
        stroke(&mut pm, &arm, BODY, (0.26 * r) as f32);
    }
    for side in [-1.0, 1.0] {
        let f = pose.foot(side);
        let foot = Ellipse::new(f + Vec2::new(0.06 * r * side, 0.0), Vec2::new(0.27 * r, 0.14 * r), pose.tilt);
        fill_outlined(&mut pm, &foot.to_path(0.1), BODY, ink_w);
    }

    let body = body_path(pose);
    fill_outlined(&mut pm, &body, BODY, ink_w);
    let sheen =
        map_path(&Ellipse::new(Point::new(-0.42, -0.55), Vec2::new(0.2, 0.12), -0.6).to_path(1e-3), |p| pose.warp(p));
    fill(&mut pm, &sheen, BODY_LIGHT, 0.9);

    // Face, warped with the body so that it squashes along.
    let w = |x: f64, y: f64| Point::new(x, y);
    for side in [-1.0, 1.0] {
        let cheek = Ellipse::new(w(0.56 * side, 0.12), Vec2::new(0.13, 0.08), 0.0).to_path(1e-3);
        fill(&mut pm, &map_path(&cheek, |p| pose.warp(p)), CHEEK, 0.35);
        let c = w(0.34 * side, -0.22);
        let open = (1.0 - pose.blink).clamp(0.08, 1.0);
        let white = Ellipse::new(c, Vec2::new(0.19, 0.24 * open), 0.0).to_path(1e-3);
        fill_outlined(&mut pm, &map_path(&white, |p| pose.warp(p)), [255, 255, 255], ink_w * 0.8);
        if pose.blink < 0.6 {
            let pc = c + Vec2::new(0.07 * pose.look.x, 0.09 * pose.look.y * open);
            let pupil = Ellipse::new(pc, Vec2::new(0.1, 0.11 * open), 0.0).to_path(1e-3);
            fill(&mut pm, &map_path(&pupil, |p| pose.warp(p)), INK, 1.0);
            let glint = Ellipse::new(pc + Vec2::new(0.035, -0.045 * open), Vec2::new(0.035, 0.035 * open), 0.0);
            fill(&mut pm, &map_path(&glint.to_path(1e-3), |p| pose.warp(p)), [255, 255, 255], 1.0);
        }
    }
    let open = pose.mouth_open.clamp(0.0, 1.0);
    let mut mouth = BezPath::new();
    mouth.move_to(w(-0.2, 0.16));
    mouth.quad_to(w(0.0, 0.22), w(0.2, 0.16));
    mouth.quad_to(w(0.0, 0.24 + 0.36 * open), w(-0.2, 0.16));
    mouth.close_path();
    fill_outlined(&mut pm, &map_path(&mouth, |p| pose.warp(p)), MOUTH, ink_w * 0.8);

    // Hands on top, so a raised hand reads clearly.
    for side in [-1.0, 1.0] {
        let hand = Ellipse::new(pose.hand(side), Vec2::new(0.17 * r, 0.17 * r), 0.0);
        fill_outlined(&mut pm, &hand.to_path(0.1), BODY, ink_w);
    }

    let mut out = Vec::with_capacity(pm.data().len());
    for p in pm.pixels() {
        let c = p.demultiply();
        out.extend_from_slice(&[c.red(), c.green(), c.blue(), c.alpha()]);
    }
    out
}

fn map_path(path: &BezPath, f: impl Fn(Point) -> Point) -> BezPath {
    path.elements()
        .iter()
        .map(|el| match *el {
            PathEl::MoveTo(p) => PathEl::MoveTo(f(p)),
            PathEl::LineTo(p) => PathEl::LineTo(f(p)),
            PathEl::QuadTo(a, b) => PathEl::QuadTo(f(a), f(b)),
            PathEl::CurveTo(a, b, c) => PathEl::CurveTo(f(a), f(b), f(c)),
            PathEl::ClosePath => PathEl::ClosePath,
        })
        .collect()
}

fn to_skia(path: &BezPath) -> Option<tiny_skia::Path> {
    let mut b = PathBuilder::new();
    let f = |v: f64| v as f32;
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => b.move_to(f(p.x), f(p.y)),
            PathEl::LineTo(p) => b.line_to(f(p.x), f(p.y)),
            PathEl::QuadTo(c, p) => b.quad_to(f(c.x), f(c.y), f(p.x), f(p.y)),
            PathEl::CurveTo(a, c, p) => b.cubic_to(f(a.x), f(a.y), f(c.x), f(c.y), f(p.x), f(p.y)),
            PathEl::ClosePath => b.close(),
        }
    }
    b.finish()
}

fn paint(c: [u8; 3], alpha: f32) -> Paint<'static> {
    let mut p = Paint { anti_alias: true, ..Paint::default() };
    p.set_color(
        Color::from_rgba(c[0] as f32 / 255.0, c[1] as f32 / 255.0, c[2] as f32 / 255.0, alpha.clamp(0.0, 1.0))
            .unwrap_or(Color::BLACK),
    );
    p
}

fn fill(pm: &mut Pixmap, path: &BezPath, c: [u8; 3], alpha: f32) {
    if let Some(p) = to_skia(path) {
        pm.fill_path(&p, &paint(c, alpha), FillRule::Winding, Transform::identity(), None);
    }
}

fn stroke(pm: &mut Pixmap, path: &BezPath, c: [u8; 3], width: f32) {
    if let Some(p) = to_skia(path) {
        let s = Stroke { width, line_cap: LineCap::Round, ..Stroke::default() };
        pm.stroke_path(&p, &paint(c, 1.0), &s, Transform::identity(), None);
    }
}

fn fill_outlined(pm: &mut Pixmap, path: &BezPath, c: [u8; 3], ink_w: f32) {
    if let Some(p) = to_skia(path) {
        pm.fill_path(&p, &paint(c, 1.0), FillRule::Winding, Transform::identity(), None);
        let s = Stroke { width: ink_w, ..Stroke::default() };
        pm.stroke_path(&p, &paint(INK, 1.0), &s, Transform::identity(), None);
    }
}
