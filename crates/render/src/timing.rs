//! Timing edits shared by every output format: trim, ping-pong, speed, fps resampling and the
//! loop count. They work on a *schedule*, the list of (source frame, delay) pairs that an
//! encoder plays, so the same edit applies to an [`Animation`], to rendered frames and to the
//! driving GIF's frames when they are composed beside the text.

use wakey_core::Animation;

use crate::RenderError;

/// Delays are clamped to this after speeding up, so that a frame never gets 0 ms (which
/// players read as "unspecified" and play as 100 ms).
pub const MIN_DELAY_MS: u32 = 1;
/// The highest `--fps` accepted: more than any player shows.
pub const MAX_FPS: f64 = 120.0;
/// The most frames a schedule may have, so a huge fps or ping-pong cannot exhaust memory.
pub const MAX_FRAMES: usize = 10_000;

/// How to retime an animation. The default changes nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    /// Keep only source frames `start..end` (end exclusive, clamped to the frame count).
    pub trim: Option<(usize, usize)>,
    /// Play forward, then backward without repeating the end frames.
    pub ping_pong: bool,
    /// Playback speed factor: 2 halves every delay.
    pub speed: f64,
    /// Resample to a constant frame rate, picking the frame showing at each tick.
    pub fps: Option<f64>,
    /// How many times to play: 0 = forever (the default), 1 = once.
    pub loops: u32,
}

impl Default for Timing {
    fn default() -> Self {
        Timing { trim: None, ping_pong: false, speed: 1.0, fps: None, loops: 0 }
    }
}

/// One played frame: which source frame, for how long.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Step {
    /// Index of the source frame (from 0).
    pub frame: usize,
    /// How long it shows, in ms (at least [`MIN_DELAY_MS`]).
    pub delay_ms: u32,
}

impl Timing {
    /// Whether the schedule differs from playing every frame as it is.
    pub fn changes_frames(&self) -> bool {
        self.trim.is_some() || self.ping_pong || self.speed != 1.0 || self.fps.is_some()
    }

    /// Checks the ranges: speed 0.01 to 100, fps above 0 and at most [`MAX_FPS`], a
    /// non-empty trim.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::InvalidTiming(m));
        if !(self.speed.is_finite() && (0.01..=100.0).contains(&self.speed)) {
            return bad(format!("speed must be from 0.01 to 100, got {}", self.speed));
        }
        if let Some(f) = self.fps {
            if !(f.is_finite() && f > 0.0 && f <= MAX_FPS) {
                return bad(format!("fps must be above 0 and at most {MAX_FPS}, got {f}"));
            }
        }
        if let Some((a, b)) = self.trim {
            if a >= b {
                return bad(format!("the trim range {a}..{b} is empty"));
            }
        }
        Ok(())
    }

    /// The schedule for source frames with these delays (0 ms plays as 100 ms, as everywhere).
    pub fn schedule(&self, delays_ms: &[u32]) -> Result<Vec<Step>, RenderError> {
        self.validate()?;
        let n = delays_ms.len();
        if n == 0 {
            return Err(RenderError::NoFrames);
        }
        let (a, b) = self.trim.unwrap_or((0, n));
        let b = b.min(n);
        if a >= b {
            return Err(RenderError::InvalidTiming(format!(
                "the trim range {a}..{b} holds no frame: the animation has {n} frames (0..{n})"
            )));
        }
        let play = |d: u32| if d == 0 { 100 } else { d };
        let mut steps: Vec<Step> = (a..b).map(|i| Step { frame: i, delay_ms: play(delays_ms[i]) }).collect();
        // Forward then back without repeating either end (two frames stay two frames).
        if self.ping_pong && steps.len() > 2 {
            let back: Vec<Step> = steps[1..steps.len() - 1].iter().rev().copied().collect();
            steps.extend(back);
        }
        if self.speed != 1.0 {
            // Cumulative rounding, so the total duration scales exactly (to the ms).
            let mut t = 0.0f64;
            let mut prev = 0u64;
            for s in &mut steps {
                t += s.delay_ms as f64 / self.speed;
                let end = t.round() as u64;
                s.delay_ms = (end.saturating_sub(prev) as u32).max(MIN_DELAY_MS);
                prev = end.max(prev + MIN_DELAY_MS as u64);
            }
        }
        if let Some(fps) = self.fps {
            steps = resample(&steps, fps)?;
        }
        if steps.len() > MAX_FRAMES {
            return Err(RenderError::InvalidTiming(format!(
                "the retimed animation has {} frames; the limit is {MAX_FRAMES}",
                steps.len()
            )));
        }
        Ok(steps)
    }
}

/// Constant-rate resampling: tick k at k/fps s shows the frame whose interval holds it.
/// Delays are whole ms with cumulative rounding, so the total stays the source's.
fn resample(steps: &[Step], fps: f64) -> Result<Vec<Step>, RenderError> {
    let total: u64 = steps.iter().map(|s| s.delay_ms as u64).sum();
    let period = 1000.0 / fps;
    let ticks = ((total as f64 / period).round() as usize).max(1);
    if ticks > MAX_FRAMES {
        return Err(RenderError::InvalidTiming(format!(
            "{fps} fps over {total} ms makes {ticks} frames; the limit is {MAX_FRAMES}"
        )));
    }
    let mut out = Vec::with_capacity(ticks);
    let (mut i, mut end_i) = (0usize, steps[0].delay_ms as u64);
    let mut prev = 0u64;
    for k in 0..ticks {
        // Sample at the middle of the tick, so a frame shorter than a tick is still seen
        // when it covers the tick's centre.
        let t = (k as f64 + 0.5) * period;
        while (end_i as f64) <= t && i + 1 < steps.len() {
            i += 1;
            end_i += steps[i].delay_ms as u64;
        }
        let end = if k + 1 == ticks { total } else { ((k + 1) as f64 * period).round() as u64 };
        out.push(Step { frame: steps[i].frame, delay_ms: (end.saturating_sub(prev) as u32).max(MIN_DELAY_MS) });
        prev = end;
    }
    Ok(out)
}

/// The animation retimed: frames picked by the schedule, delays replaced.
pub fn retime_animation(anim: &Animation, steps: &[Step]) -> Result<Animation, RenderError> {
    if let Some(s) = steps.iter().find(|s| s.frame >= anim.frames.len()) {
        return Err(RenderError::FrameOutOfRange { index: s.frame, count: anim.frames.len() });
    }
    Ok(Animation {
        outline: anim.outline.clone(),
        frames: steps.iter().map(|s| anim.frames[s.frame].clone()).collect(),
        delays_ms: steps.iter().map(|s| s.delay_ms).collect(),
    })
}

/// Items (rendered frames, GIF frames) picked by the schedule, cycling when the source has
/// fewer items than the schedule expects (a GIF shorter than the animation).
pub fn pick<T: Clone>(items: &[T], steps: &[Step]) -> Result<Vec<T>, RenderError> {
    if items.is_empty() {
        return Err(RenderError::NoFrames);
    }
    Ok(steps.iter().map(|s| items[s.frame % items.len()].clone()).collect())
}

/// Rewrites the loop count of an SVG from [`crate::encode_svg`] or [`crate::encode_svg_css`]:
/// SMIL `repeatCount` with `fill="freeze"`, CSS `animation-iteration-count` with `forwards`,
/// so that a finite animation stops on its last frame. 0 keeps "forever".
pub fn svg_with_loops(svg: String, loops: u32) -> String {
    if loops == 0 {
        return svg;
    }
    let smil = svg.replace("repeatCount=\"indefinite\"", &format!("repeatCount=\"{loops}\" fill=\"freeze\""));
    // Only inside the style sheet: the title (user text) could hold the same words.
    match (smil.find("<style>"), smil.find("</style>")) {
        (Some(a), Some(b)) if a < b => {
            let css = smil[a..b].replace(" step-end infinite}", &format!(" step-end {loops} forwards}}"));
            format!("{}{css}{}", &smil[..a], &smil[b..])
        }
        _ => smil,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(s: &[Step]) -> Vec<usize> {
        s.iter().map(|s| s.frame).collect()
    }
    fn total(s: &[Step]) -> u64 {
        s.iter().map(|s| s.delay_ms as u64).sum()
    }

    #[test]
    fn default_plays_every_frame() {
        let s = Timing::default().schedule(&[80, 0, 120]).unwrap();
        assert_eq!(frames(&s), [0, 1, 2]);
        assert_eq!(s.iter().map(|s| s.delay_ms).collect::<Vec<_>>(), [80, 100, 120]);
        assert!(!Timing::default().changes_frames());
    }

    #[test]
    fn trim_and_ping_pong() {
        let t = Timing { trim: Some((1, 5)), ping_pong: true, ..Default::default() };
        let s = t.schedule(&[100; 8]).unwrap();
        assert_eq!(frames(&s), [1, 2, 3, 4, 3, 2]);
        // An end past the last frame is clamped; a start past it is an error.
        let t = Timing { trim: Some((6, 99)), ..Default::default() };
        assert_eq!(frames(&t.schedule(&[100; 8]).unwrap()), [6, 7]);
        let t = Timing { trim: Some((9, 12)), ..Default::default() };
        assert!(t.schedule(&[100; 8]).unwrap_err().to_string().contains("0..8"));
        let t = Timing { trim: Some((3, 3)), ..Default::default() };
        assert!(t.schedule(&[100; 8]).is_err());
    }

    #[test]
    fn speed_scales_the_total_exactly() {
        let t = Timing { speed: 3.0, ..Default::default() };
        let s = t.schedule(&[100; 7]).unwrap();
        assert_eq!(total(&s), 233, "700 ms / 3, rounded once");
        assert!(s.iter().all(|s| (33..=34).contains(&s.delay_ms)));
        let t = Timing { speed: 0.5, ..Default::default() };
        assert_eq!(total(&t.schedule(&[80, 20]).unwrap()), 200);
        assert!(Timing { speed: 0.0, ..Default::default() }.schedule(&[1]).is_err());
        assert!(Timing { speed: f64::NAN, ..Default::default() }.schedule(&[1]).is_err());
    }

    #[test]
    fn fps_resamples_and_keeps_duration() {
        // 100 ms frames at 25 fps: each frame shown for 2.5 ticks.
        let t = Timing { fps: Some(25.0), ..Default::default() };
        let s = t.schedule(&[100; 4]).unwrap();
        assert_eq!(s.len(), 10);
        assert_eq!(total(&s), 400);
        assert!(s.iter().all(|s| s.delay_ms == 40));
        // Tick centres at 20, 60, 100 ... ms; a frame boundary at a centre shows the later frame.
        assert_eq!(frames(&s), [0, 0, 1, 1, 1, 2, 2, 3, 3, 3]);
        // Down-sampling drops frames but keeps order and duration.
        let t = Timing { fps: Some(5.0), ..Default::default() };
        let s = t.schedule(&[50; 10]).unwrap();
        assert_eq!(frames(&s), [2, 6, 9], "2.5 ticks round to 3, centred at 100, 300, 500 ms");
        assert_eq!(total(&s), 500);
        assert!(Timing { fps: Some(1000.0), ..Default::default() }.schedule(&[1]).is_err());
        let long = Timing { fps: Some(120.0), ..Default::default() };
        assert!(long.schedule(&[60_000; 100]).is_err(), "frame limit");
    }

    #[test]
    fn retime_and_pick_follow_the_schedule() {
        let steps = [Step { frame: 2, delay_ms: 5 }, Step { frame: 0, delay_ms: 7 }];
        assert_eq!(pick(&["a", "b", "c"], &steps).unwrap(), ["c", "a"]);
        assert_eq!(pick(&["a", "b"], &steps).unwrap(), ["a", "a"], "cycles");
        assert!(pick::<u8>(&[], &steps).is_err());
        let anim = Animation { outline: Default::default(), frames: vec![vec![]; 2], delays_ms: vec![1, 1] };
        assert!(retime_animation(&anim, &steps).is_err());
        let ok = retime_animation(&anim, &steps[1..]).unwrap();
        assert_eq!(ok.delays_ms, [7]);
    }

    #[test]
    fn svg_loops_are_rewritten() {
        let smil = "<svg><title>step-end infinite}</title><animate repeatCount=\"indefinite\"/></svg>".to_string();
        let out = svg_with_loops(smil.clone(), 3);
        assert!(out.contains("repeatCount=\"3\" fill=\"freeze\""));
        assert!(out.contains("<title>step-end infinite}</title>"));
        assert_eq!(svg_with_loops(smil.clone(), 0), smil);
        let css = "<svg><style>.a{animation:a 1s step-end infinite}</style></svg>".to_string();
        assert!(svg_with_loops(css, 2).contains("step-end 2 forwards}"));
    }
}
