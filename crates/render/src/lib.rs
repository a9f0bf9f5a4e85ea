//! Rendering and encoding: outlines to pixels, and animations to files (as bytes; no I/O).

// INTERFACE (implemented by the render stage):
//
// pub struct Rgba { pub width: u32, pub height: u32, pub data: Vec<u8> }   // premultiplied? no: straight RGBA8
// pub enum Background { Transparent, Color([u8; 4]) }
// pub struct Style { pub color: [u8; 4], pub background: Background }
// pub struct Canvas { pub width: u32, pub height: u32, pub scale: f64, pub offset: Vec2 }
// impl Canvas { pub fn fit(anim: &Animation, margin: f64, scale: f64) -> Canvas }     // holds every frame
// pub fn render_frame(anim: &Animation, frame: usize, style: &Style, canvas: &Canvas) -> Rgba;
// pub fn encode_gif(frames: &[Rgba], delays_ms: &[u32], opts: &GifOptions) -> Result<Vec<u8>, RenderError>;
// pub fn encode_svg(anim: &Animation, style: &Style, canvas: &Canvas, title: &str) -> String;
// pub fn contact_sheet(frames: &[Rgba], columns: u32) -> Result<Vec<u8> /*PNG*/, RenderError>;
// pub fn draw_keypoints(frame: &Rgba, points: &[Point], confidence: Option<&[f32]>) -> Rgba;
