//! `wakey::Limits` and `Budget`: every bound stops what it should, says which bound, the
//! value and the flag that raises it, and can be turned off. Time is a fake clock here,
//! so the tests are exact and need no sleeping.

use std::cell::Cell;
use std::time::Duration;

use wakey::core::deform::DeformParams;
use wakey::{Budget, Error, Job, Limit, LimitExceeded, Limits};
use wakey_synth::bad;

fn limit_of(e: Error) -> LimitExceeded {
    match e {
        Error::Limit(l) => l,
        other => panic!("expected a limit error, got {other:?}"),
    }
}

#[test]
fn defaults_admit_ordinary_input_and_every_bound_can_be_off() {
    let l = Limits::default();
    assert_eq!(l.max_width, Some(4096));
    assert_eq!(l.max_frames, Some(2000));
    assert!(l.timeout.is_some_and(|t| t >= Duration::from_secs(60)));
    assert!(l.decode_gif(&bad::small_gif(4)).is_ok());
    let none = Limits::none();
    assert_eq!(none.decode_limits().max_frames, usize::MAX);
    assert!(none.check_text(&bad::long_text(50_000)).is_ok());
    assert!(none.decode_gif(&bad::many_frames_gif(3000)).is_ok());
}

#[test]
fn decoding_names_the_bound() {
    let l = Limits::default();
    let e = limit_of(l.decode_gif(&bad::huge_screen_gif(30_000, 30_000)).unwrap_err());
    assert_eq!((e.limit, e.value, e.max), (Limit::Width, 30_000, 4096));
    let msg = e.to_string();
    assert!(msg.contains("30000 px wide") && msg.contains("--max-width"), "{msg}");

    let e = limit_of(l.decode_gif(&bad::many_frames_gif(2500)).unwrap_err());
    assert_eq!((e.limit, e.max), (Limit::Frames, 2000));
    let tight = Limits { max_frames: Some(3), ..Limits::default() };
    assert_eq!(limit_of(tight.decode_gif(&bad::small_gif(4)).unwrap_err()).limit, Limit::Frames);
    assert!(tight.decode_gif(&bad::small_gif(3)).is_ok());

    // The bomb: 64×64 on screen, but every frame inflates 1024² pixels.
    let bomb = bad::lzw_bomb_gif(1024, 8);
    let small = Limits { max_pixels: Some(5_000_000), ..Limits::default() };
    let e = limit_of(small.decode_gif(&bomb).unwrap_err());
    assert_eq!(e.limit, Limit::Pixels);
    assert!(e.value > 5_000_000 && e.value <= 5 * 1024 * 1024, "stopped at {}", e.value);
    assert!(e.to_string().contains("--max-pixels"));
    assert!(Limits::default().decode_gif(&bomb).is_ok());

    // Broken files are not limits.
    assert!(matches!(l.decode_gif(&bad::truncated_gif()), Err(Error::Motion(_))));
    assert!(matches!(l.decode_gif(&bad::png_bytes()), Err(Error::Motion(_))));
}

#[test]
fn text_length_is_checked_before_shaping() {
    let fonts = [wakey::text::bundled::sans()];
    let budget = Budget::new(Limits { max_text_chars: Some(10), ..Limits::default() }, None);
    let e = limit_of(Job::new("eleven char").shape(&fonts, &budget).unwrap_err());
    assert_eq!((e.limit, e.value, e.max), (Limit::TextChars, 11, 10));
    assert!(e.to_string().contains("--max-text"));
    assert!(Job::new("ten chars!").shape(&fonts, &budget).is_ok());
    // Off: longer than the text crate's own fixed bound of 2,000.
    let long = Job::new(&bad::long_text(2_100));
    assert!(long.shape(&fonts, &Budget::new(Limits::default(), None)).is_err());
    let outline = long.shape(&fonts, &Budget::unlimited()).unwrap();
    assert!(outline.parts.len() > 1500);
}

/// A fake clock: every reading is `step` later than the one before.
fn ticking(step: Duration) -> (Cell<u32>, impl Fn(&Cell<u32>) -> Duration) {
    (Cell::new(0), move |c: &Cell<u32>| {
        c.set(c.get() + 1);
        step * c.get()
    })
}

#[test]
fn time_is_checked_between_tracking_frames() {
    let gif = Limits::default().decode_gif(&bad::small_gif(40)).unwrap();
    let job = Job::new("Hi");
    let (calls, read) = ticking(Duration::from_secs(1));
    let clock = || read(&calls);
    let limits = Limits { timeout: Some(Duration::from_secs(10)), ..Limits::default() };
    let e = limit_of(job.track(&gif, &Budget::new(limits, Some(&clock))).unwrap_err());
    assert_eq!(e.limit, Limit::Time);
    assert_eq!(e.max, 10_000);
    assert!(e.value > 10_000, "{e}");
    // It stopped mid-way, not before the first frame or after the last.
    let during = e.during.clone().unwrap();
    let frame: usize = during.trim_start_matches("tracking frame ").parse().unwrap_or_else(|_| panic!("{during}"));
    assert!((2..40).contains(&frame), "{during}");
    assert!(e.to_string().contains("--timeout"), "{e}");
    // No clock, or no time limit: the same job finishes.
    assert!(job.track(&gif, &Budget::new(limits, None)).is_ok());
    let (calls, read) = ticking(Duration::from_secs(1));
    let clock = || read(&calls);
    assert!(job.track(&gif, &Budget::new(Limits { timeout: None, ..limits }, Some(&clock))).is_ok());
}

#[test]
fn time_is_checked_between_deformation_frames() {
    let gif = Limits::default().decode_gif(&bad::small_gif(30)).unwrap();
    let fonts = [wakey::text::bundled::sans()];
    let mut job = Job::new("Hi");
    // Frame by frame, so that there is a check before every frame's solve.
    job.params.deform = DeformParams::default().with_solve(|s| s.smoothness = None);
    let outline = job.shape(&fonts, &Budget::unlimited()).unwrap();
    let tracks = job.track(&gif, &Budget::unlimited()).unwrap().0;
    let delays = wakey::pipeline::gif_delays(&gif);
    let (calls, read) = ticking(Duration::from_millis(100));
    let clock = || read(&calls);
    let limits = Limits { timeout: Some(Duration::from_secs(4)), ..Limits::default() };
    let budget = Budget::new(limits, Some(&clock));
    let mut seen = 0;
    let e = job.deform(&outline, &tracks, &delays, None, &budget, &mut |_, done, _| seen = done).unwrap_err();
    let e = limit_of(e);
    assert_eq!(e.limit, Limit::Time);
    let during = e.during.unwrap();
    assert!(during.starts_with("aligning frame") || during.starts_with("solving frame"), "{during}");
    assert!(seen < 30, "all {seen} frames ran");
    // The whole run within a generous budget matches the unbudgeted one.
    let free = job.deform(&outline, &tracks, &delays, None, &Budget::unlimited(), &mut |_, _, _| {}).unwrap();
    let (calls, read) = ticking(Duration::from_millis(1));
    let clock = || read(&calls);
    let ok = job
        .deform(&outline, &tracks, &delays, None, &Budget::new(Limits::default(), Some(&clock)), &mut |_, _, _| {})
        .unwrap();
    assert_eq!(ok.animation.frames, free.animation.frames);
}

#[test]
fn generate_checks_gif_text_and_time_together() {
    let gif = Limits::none().decode_gif(&bad::small_gif(12)).unwrap();
    let source = wakey::Source::bundled_text("inter").unwrap();
    let run = |text: &str, budget: Budget<'_>| {
        let mut s = wakey::Settings::default();
        s.text.text = text.into();
        let opts = wakey::RunOptions { budget, ..wakey::RunOptions::default() };
        wakey::generate(&source, wakey::Motion::Tracker, &s, &gif, opts)
    };
    let few = Budget::new(Limits { max_frames: Some(10), ..Limits::default() }, None);
    assert_eq!(limit_of(run("Hey", few).unwrap_err()).limit, Limit::Frames);
    let r = run("Hey", Budget::new(Limits::default(), None)).unwrap();
    assert_eq!(r.project.animation.frames.len(), 12);
    // Control characters (NUL, ESC, bidi override, ...) are dropped, not drawn.
    let r = run(&bad::control_text(), Budget::unlimited()).unwrap();
    let drawn: String = r.project.animation.outline.parts.iter().map(|p| p.text.as_str()).collect();
    assert!(drawn.chars().all(|c| !c.is_control()) && drawn.contains('k'), "{drawn:?}");
}

#[test]
fn decode_animation_reads_apng_and_webp_under_the_same_limits() {
    let g = Limits::default().decode_gif(&bad::small_gif(4)).unwrap();
    let (frames, delays) = (wakey::gif_frames(&g), wakey::gif_delays(&g));
    let apng = wakey::render::encode_apng_loops(&frames, &delays, 0).unwrap();
    let webp = wakey::render::encode_webp_loops(&frames, &delays, 0).unwrap();
    for bytes in [&apng, &webp] {
        let d = Limits::default().decode_animation(bytes).unwrap();
        assert_eq!((d.width, d.height, d.frames.len()), (g.width, g.height, 4));
        assert_eq!(d.frames, g.frames, "lossless: the same frames as the GIF");
        // The frame bound holds for every format, as a limit error naming its flag.
        let e = limit_of(Limits { max_frames: Some(3), ..Limits::default() }.decode_animation(bytes).unwrap_err());
        assert_eq!((e.limit, e.value, e.max), (Limit::Frames, 4, 3));
    }
    assert!(matches!(Limits::default().decode_animation(&apng[..apng.len() / 2]), Err(Error::Motion(_))));
    assert!(matches!(Limits::default().decode_animation(b"not an animation"), Err(Error::Motion(_))));
    // A video needs the `video` feature's decoder; without it the error says so.
    let mp4 = b"\x00\x00\x00\x18ftypisom\x00\x00\x00\x00isomiso2".to_vec();
    let e = Limits::default().decode_animation_with(&mp4, None).unwrap_err().to_string();
    assert!(e.contains("needs a video decoder"), "{e}");
}
