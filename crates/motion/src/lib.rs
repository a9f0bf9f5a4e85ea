//! Motion: decode the driving GIF, find the character, and track key points on it.

// INTERFACE (implemented by the motion stage):
//
// pub struct Frame { pub rgba: Vec<u8>, pub delay_ms: u32 }      // fully composited canvas
// pub struct DecodedGif { pub width: u32, pub height: u32, pub frames: Vec<Frame> }
// pub struct DecodeLimits { pub max_width: u32, pub max_height: u32, pub max_frames: usize,
//                           pub max_total_pixels: u64 }            // impl Default
// pub fn decode_gif(bytes: &[u8], limits: &DecodeLimits) -> Result<DecodedGif, MotionError>;
// pub trait KeypointSource { fn keypoints(&self, gif: &DecodedGif) -> Result<KeypointTracks, MotionError>; }
// pub struct Tracker { pub params: TrackerParams }  impl KeypointSource   // built-in, model-free
// pub struct TrackerParams { pub count: usize /*N, default 10*/, pub background: Option<[u8; 3]> }
// pub struct FileKeypoints(pub KeypointTracks)     impl KeypointSource   // checks frame count, rescales size
// pub fn foreground_mask(gif: &DecodedGif, frame: usize, background: Option<[u8;3]>) -> Mask;
