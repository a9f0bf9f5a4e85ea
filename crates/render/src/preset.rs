//! Sticker presets: each platform's rules as data, with where each rule comes from, and a
//! check of finished bytes against them (read back with decoders, not taken from the encoder).
//!
//! The search for settings that meet a byte budget is the caller's (the `wakey` facade's
//! `export_preset`), since it needs the whole pipeline and, for WebM, an external encoder.
//! Byte budgets are read in the stricter decimal sense (64 KB = 64 000 bytes).

use std::io::{Cursor, Read};

use crate::RenderError;

/// A platform's sticker format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Preset {
    /// Telegram animated sticker: `.tgs` (gzipped Lottie).
    Telegram,
    /// Telegram video sticker: WebM VP9.
    TelegramVideo,
    /// WhatsApp animated sticker: animated WebP.
    WhatsApp,
    /// Discord sticker: APNG.
    Discord,
}

/// The container a preset writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Container {
    /// Telegram's gzipped Lottie JSON.
    Tgs,
    /// WebM video (VP9).
    Webm,
    /// Animated WebP.
    Webp,
    /// Animated PNG.
    Apng,
    /// GIF.
    Gif,
}

impl Container {
    /// The lower-case name, as the file extension: `tgs`, `webm`, `webp`, `apng`, `gif`.
    pub fn name(self) -> &'static str {
        match self {
            Container::Tgs => "tgs",
            Container::Webm => "webm",
            Container::Webp => "webp",
            Container::Apng => "apng",
            Container::Gif => "gif",
        }
    }
}

/// How the canvas must be sized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SideRule {
    /// Exactly this many pixels wide and high.
    Exact {
        /// Required width, in pixels.
        width: u32,
        /// Required height, in pixels.
        height: u32,
    },
    /// One side exactly `side` pixels, the other at most that.
    OneSide {
        /// The side length, in pixels.
        side: u32,
    },
}

/// A platform's rules. Every field is checked by [`Rules::violations`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rules {
    /// The file type the platform takes.
    pub container: Container,
    /// The canvas size it takes.
    pub size: SideRule,
    /// The longest playing time of one loop, in ms.
    pub max_duration_ms: Option<u32>,
    /// The highest frame rate (frames a second; for frames of varying length, that of the
    /// shortest frame).
    pub max_fps: Option<f64>,
    /// The shortest frame, in ms.
    pub min_frame_ms: Option<u32>,
    /// The largest file, in bytes.
    pub max_bytes: u64,
    /// The file must have no audio stream (video stickers).
    pub no_audio: bool,
    /// The video codec, as ffprobe names it.
    pub codec: Option<&'static str>,
    /// The Lottie document must be 60 fps and hold no solid layer (Telegram's `.tgs`).
    pub tgs: bool,
    /// Where the rules come from.
    pub sources: &'static [&'static str],
}

/// What to aim for: the canvas and padding the preset draws on, and the settings it tries,
/// best first, until the output fits [`Rules::max_bytes`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Canvas side in pixels (square).
    pub side: u32,
    /// Empty pixels kept around the art on every side.
    pub padding: f64,
    /// Frame rates to try, highest first; the animation is resampled to each (never above the
    /// source's own rate).
    pub fps: &'static [f64],
    /// Quality settings to try for each frame rate, best first: VP9 CRF for WebM, lossy WebP
    /// quality (with the `lossy-webp` build), coordinate decimals for `.tgs`; empty when the
    /// format is lossless with nothing to trade.
    pub quality: &'static [f32],
}

const TELEGRAM_STICKERS: &str = "Telegram, \"Stickers\" (telegram.org/stickers): animated stickers \
     512×512, at most 3 s, looped, at most 64 KB, 60 fps, no solids/images/texts; video stickers \
     WebM VP9, one side 512 px and the other at most 512, at most 3 s, at most 30 fps, at most \
     256 KB, no audio stream";
const TELEGRAM_BOT_API: &str = "Telegram Bot API, \"InputSticker\"/\"createNewStickerSet\" \
     (core.telegram.org/bots/api): .tgs animated stickers and .webm video stickers must meet \
     the requirements at core.telegram.org/stickers";
const WHATSAPP: &str = "WhatsApp, stickers sample app README (github.com/WhatsApp/stickers, Android): \
     animated stickers are WebP, 512×512, under 500 KB, at most 10 s, each frame at least 8 ms; \
     16 px of margin recommended";
const DISCORD: &str = "Discord support, \"Discord Stickers FAQ\": custom stickers are PNG, APNG or \
     Lottie, 320×320, at most 512 KB";

impl Preset {
    /// Every preset, in the order help texts list them.
    pub const ALL: [Preset; 4] = [Preset::Telegram, Preset::TelegramVideo, Preset::WhatsApp, Preset::Discord];

    /// The name `--preset` takes.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Telegram => "telegram",
            Preset::TelegramVideo => "telegram-video",
            Preset::WhatsApp => "whatsapp",
            Preset::Discord => "discord",
        }
    }

    /// The preset of a name (case and surrounding space ignored).
    pub fn from_name(name: &str) -> Result<Preset, RenderError> {
        let n = name.trim().to_ascii_lowercase();
        Preset::ALL.into_iter().find(|p| p.name() == n).ok_or_else(|| {
            let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
            RenderError::InvalidPreset(format!("unknown preset '{name}': use one of {}", names.join(", ")))
        })
    }

    /// The platform's rules, with their sources.
    pub fn rules(self) -> Rules {
        match self {
            Preset::Telegram => Rules {
                container: Container::Tgs,
                size: SideRule::Exact { width: 512, height: 512 },
                max_duration_ms: Some(3000),
                max_fps: Some(60.0),
                min_frame_ms: None,
                max_bytes: 64_000,
                no_audio: false,
                codec: None,
                tgs: true,
                sources: &[TELEGRAM_STICKERS, TELEGRAM_BOT_API],
            },
            Preset::TelegramVideo => Rules {
                container: Container::Webm,
                size: SideRule::OneSide { side: 512 },
                max_duration_ms: Some(3000),
                max_fps: Some(30.0),
                min_frame_ms: None,
                max_bytes: 256_000,
                no_audio: true,
                codec: Some("vp9"),
                tgs: false,
                sources: &[TELEGRAM_STICKERS, TELEGRAM_BOT_API],
            },
            Preset::WhatsApp => Rules {
                container: Container::Webp,
                size: SideRule::Exact { width: 512, height: 512 },
                max_duration_ms: Some(10_000),
                max_fps: None,
                min_frame_ms: Some(8),
                max_bytes: 500_000,
                no_audio: false,
                codec: None,
                tgs: false,
                sources: &[WHATSAPP],
            },
            Preset::Discord => Rules {
                container: Container::Apng,
                size: SideRule::Exact { width: 320, height: 320 },
                max_duration_ms: None,
                max_fps: None,
                min_frame_ms: None,
                max_bytes: 512_000,
                no_audio: false,
                codec: None,
                tgs: false,
                sources: &[DISCORD],
            },
        }
    }

    /// What the preset draws and which settings it tries.
    pub fn plan(self) -> Plan {
        match self {
            // Fewer keyframes, then fewer decimals, shrink a Lottie document; playback stays
            // at 60 fps.
            Preset::Telegram => {
                Plan { side: 512, padding: 16.0, fps: &[30.0, 20.0, 15.0, 10.0, 8.0, 5.0], quality: &[2.0, 1.0, 0.0] }
            }
            // Whole-millisecond frame lengths only (40, 50, 80, 100 ms), so the video's rate
            // is exact; CRF from VP9's best usable to its coarsest.
            Preset::TelegramVideo => Plan {
                side: 512,
                padding: 16.0,
                fps: &[25.0, 20.0, 12.5, 10.0],
                quality: &[30.0, 36.0, 42.0, 48.0, 55.0, 63.0],
            },
            Preset::WhatsApp => Plan {
                side: 512,
                padding: 16.0,
                fps: &[25.0, 20.0, 15.0, 12.5, 10.0, 8.0, 5.0],
                quality: &[90.0, 80.0, 70.0, 60.0, 50.0, 40.0],
            },
            Preset::Discord => {
                Plan { side: 320, padding: 10.0, fps: &[25.0, 20.0, 15.0, 12.5, 10.0, 8.0, 5.0], quality: &[] }
            }
        }
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a finished file is, as read back from its bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// The container the bytes turned out to be.
    pub container: Container,
    /// Width, in pixels.
    pub width: u32,
    /// Height, in pixels.
    pub height: u32,
    /// Frames in one loop.
    pub frames: usize,
    /// One loop's playing time in ms.
    pub duration_ms: f64,
    /// The frame rate of the shortest frame (for video, the stream's rate).
    pub max_fps: f64,
    /// The shortest frame in ms.
    pub min_frame_ms: f64,
    /// File size, in bytes.
    pub bytes: u64,
    /// Whether the file has an audio stream (WebM only; false otherwise).
    pub has_audio: bool,
    /// The video codec (WebM only).
    pub codec: Option<String>,
    /// `.tgs`: the Lottie frame rate `fr`.
    pub lottie_fr: Option<f64>,
    /// `.tgs`: whether a solid layer (`ty` 1) is present.
    pub has_solid: bool,
}

impl Rules {
    /// Every rule `m` breaks, each as a sentence; empty when it passes.
    pub fn violations(&self, m: &Measured) -> Vec<String> {
        let mut v = Vec::new();
        if m.container != self.container {
            v.push(format!("the file is {}, not {}", m.container.name(), self.container.name()));
        }
        match self.size {
            SideRule::Exact { width, height } if (m.width, m.height) != (width, height) => {
                v.push(format!("the size is {}×{}, not {width}×{height}", m.width, m.height));
            }
            SideRule::OneSide { side } if m.width.max(m.height) != side || m.width.min(m.height) > side => {
                v.push(format!("the size is {}×{}: one side must be {side} px, the other at most", m.width, m.height));
            }
            _ => {}
        }
        if let Some(max) = self.max_duration_ms {
            // Half a millisecond of slack for rates that are not whole milliseconds.
            if m.duration_ms > max as f64 + 0.5 {
                v.push(format!("it plays {:.0} ms, more than {max} ms", m.duration_ms));
            }
        }
        if let Some(max) = self.max_fps {
            if m.max_fps > max + 1e-6 {
                v.push(format!("its frame rate is {:.2} fps, more than {max}", m.max_fps));
            }
        }
        if let Some(min) = self.min_frame_ms {
            if m.min_frame_ms < min as f64 {
                v.push(format!("a frame lasts {:.1} ms, less than {min} ms", m.min_frame_ms));
            }
        }
        if m.bytes > self.max_bytes {
            v.push(format!("it is {} bytes, more than {}", m.bytes, self.max_bytes));
        }
        if let Some(c) = self.codec {
            if m.codec.as_deref() != Some(c) {
                v.push(format!("its codec is {}, not {c}", m.codec.as_deref().unwrap_or("unknown")));
            }
        }
        if self.no_audio && m.has_audio {
            v.push("it has an audio stream".into());
        }
        if self.tgs {
            if m.lottie_fr != Some(60.0) {
                v.push(format!("its Lottie frame rate is {:?}, not 60", m.lottie_fr));
            }
            if m.has_solid {
                v.push("it has a solid layer, which Telegram refuses".into());
            }
        }
        v
    }
}

/// Reads a finished `.tgs`, WebP, APNG or GIF back (WebM needs a video prober such as
/// ffprobe: see the facade). Corrupt input is an error, never a panic.
pub fn measure(container: Container, bytes: &[u8]) -> Result<Measured, RenderError> {
    let bad = |e: String| RenderError::InvalidPreset(format!("cannot read the {} back: {e}", container.name()));
    let mut m = Measured {
        container,
        width: 0,
        height: 0,
        frames: 0,
        duration_ms: 0.0,
        max_fps: 0.0,
        min_frame_ms: f64::INFINITY,
        bytes: bytes.len() as u64,
        has_audio: false,
        codec: None,
        lottie_fr: None,
        has_solid: false,
    };
    let mut delays: Vec<f64> = Vec::new();
    match container {
        Container::Tgs => {
            let mut json = Vec::new();
            flate2::read::GzDecoder::new(bytes)
                .take(64 << 20)
                .read_to_end(&mut json)
                .map_err(|e| bad(e.to_string()))?;
            let doc: serde_json::Value = serde_json::from_slice(&json).map_err(|e| bad(e.to_string()))?;
            let num =
                |k: &str| doc.get(k).and_then(serde_json::Value::as_f64).ok_or_else(|| bad(format!("no \"{k}\"")));
            let (fr, ip, op) = (num("fr")?, num("ip")?, num("op")?);
            if fr <= 0.0 {
                return Err(bad(format!("frame rate {fr}")));
            }
            m.width = num("w")? as u32;
            m.height = num("h")? as u32;
            m.lottie_fr = Some(fr);
            m.frames = (op - ip).round().max(0.0) as usize;
            m.duration_ms = (op - ip) * 1000.0 / fr;
            m.max_fps = fr;
            m.min_frame_ms = 1000.0 / fr;
            m.has_solid = doc["layers"]
                .as_array()
                .is_some_and(|ls| ls.iter().any(|l| l.get("ty").and_then(serde_json::Value::as_u64) == Some(1)));
            return Ok(m);
        }
        Container::Webp => {
            let mut d = image_webp::WebPDecoder::new(Cursor::new(bytes)).map_err(|e| bad(e.to_string()))?;
            (m.width, m.height) = d.dimensions();
            let size = d.output_buffer_size().ok_or_else(|| bad("too large".into()))?;
            if !d.is_animated() {
                delays.push(0.0);
            } else {
                let mut buf = vec![0; size];
                for _ in 0..d.num_frames() {
                    delays.push(d.read_frame(&mut buf).map_err(|e| bad(e.to_string()))? as f64);
                }
            }
        }
        Container::Apng => {
            let mut r = png::Decoder::new(Cursor::new(bytes)).read_info().map_err(|e| bad(e.to_string()))?;
            (m.width, m.height) = (r.info().width, r.info().height);
            let Some(actl) = r.info().animation_control else {
                return Err(bad("not animated (no acTL chunk)".into()));
            };
            let mut buf = vec![0; r.output_buffer_size().ok_or_else(|| bad("too large".into()))?];
            for _ in 0..actl.num_frames {
                r.next_frame(&mut buf).map_err(|e| bad(e.to_string()))?;
                let fc = r.info().frame_control.ok_or_else(|| bad("a frame without fcTL".into()))?;
                let den = if fc.delay_den == 0 { 100.0 } else { fc.delay_den as f64 };
                delays.push(fc.delay_num as f64 * 1000.0 / den);
            }
        }
        Container::Gif => {
            let mut o = gif::DecodeOptions::new();
            o.set_color_output(gif::ColorOutput::Indexed);
            let mut d = o.read_info(Cursor::new(bytes)).map_err(|e| bad(e.to_string()))?;
            (m.width, m.height) = (d.width() as u32, d.height() as u32);
            while let Some(f) = d.read_next_frame().map_err(|e| bad(e.to_string()))? {
                delays.push(f.delay as f64 * 10.0);
            }
        }
        Container::Webm => {
            return Err(RenderError::InvalidPreset("WebM is measured by a video prober (ffprobe)".into()))
        }
    }
    if delays.is_empty() {
        return Err(bad("no frames".into()));
    }
    m.frames = delays.len();
    m.duration_ms = delays.iter().sum();
    m.min_frame_ms = delays.iter().copied().fold(f64::INFINITY, f64::min);
    m.max_fps = if m.min_frame_ms > 0.0 { 1000.0 / m.min_frame_ms } else { f64::INFINITY };
    Ok(m)
}

/// The error for a budget that no setting met: by how much the smallest output was over.
pub fn over_budget(preset: Preset, smallest: u64, tried: String) -> RenderError {
    let budget = preset.rules().max_bytes;
    RenderError::OverBudget { preset: preset.name(), smallest, budget, over: smallest.saturating_sub(budget), tried }
}

/// A preset is its name in JSON (`"telegram-video"`), as `--preset` takes it.
impl serde::Serialize for Preset {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for Preset {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = <std::borrow::Cow<'de, str> as serde::Deserialize>::deserialize(d)?;
        Preset::from_name(&name).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_choices() {
        for p in Preset::ALL {
            assert_eq!(Preset::from_name(&format!(" {} ", p.name().to_uppercase())).unwrap(), p);
            assert!(!p.rules().sources.is_empty());
        }
        let e = Preset::from_name("myspace").unwrap_err().to_string();
        assert!(e.contains("telegram-video") && e.contains("discord"), "{e}");
    }

    #[test]
    fn rules_catch_each_breach() {
        let r = Preset::Telegram.rules();
        let ok = Measured {
            container: Container::Tgs,
            width: 512,
            height: 512,
            frames: 180,
            duration_ms: 3000.0,
            max_fps: 60.0,
            min_frame_ms: 1000.0 / 60.0,
            bytes: 63_999,
            has_audio: false,
            codec: None,
            lottie_fr: Some(60.0),
            has_solid: false,
        };
        assert!(r.violations(&ok).is_empty(), "{:?}", r.violations(&ok));
        let bad = Measured {
            width: 511,
            duration_ms: 3100.0,
            bytes: 64_001,
            has_solid: true,
            lottie_fr: Some(30.0),
            ..ok.clone()
        };
        assert_eq!(r.violations(&bad).len(), 5, "{:?}", r.violations(&bad));
        let v = Preset::TelegramVideo.rules();
        let video = Measured {
            container: Container::Webm,
            width: 512,
            height: 300,
            max_fps: 25.0,
            bytes: 1000,
            lottie_fr: None,
            codec: Some("vp9".into()),
            ..ok.clone()
        };
        assert!(v.violations(&video).is_empty(), "{:?}", v.violations(&video));
        assert_eq!(
            v.violations(&Measured {
                height: 600,
                has_audio: true,
                max_fps: 60.0,
                codec: Some("h264".into()),
                ..video
            })
            .len(),
            4
        );
    }

    #[test]
    fn corrupt_files_are_errors() {
        for c in [Container::Tgs, Container::Webp, Container::Apng, Container::Gif, Container::Webm] {
            assert!(measure(c, b"not a sticker").is_err(), "{c:?}");
        }
    }

    #[test]
    fn over_budget_says_by_how_much() {
        let e = over_budget(Preset::Discord, 600_000, "5 fps".into()).to_string();
        assert!(e.contains("88000") && e.contains("512000") && e.contains("discord"), "{e}");
    }
}
