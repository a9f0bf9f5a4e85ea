//! Word cloud layout and motion on real fonts and a synthetic character.

use kurbo::Rect;
use wakey_core::{KeypointTracks, Outline};
use wakey_motion::{DecodedGif, Frame, KeypointSource, Tracker};
use wakey_shapes::wordcloud::{animate_anchors, build_cloud, count_words, CloudParams, WordWeight};
use wakey_text::bundled;

const TEXT: &str = "Wakey wakey! The dog wakes, the dog stretches, the dog yawns. Morning light, coffee, \
    coffee, coffee. Stretch and yawn, sun and light, a slow morning walk with the dog in the park. \
    Birds sing, birds fly, the cat sleeps on, the cat dreams. Breakfast: toast, eggs, coffee, juice, \
    jam. Wake up, get up, stand up, morning again.";

fn words() -> Vec<WordWeight> {
    count_words(TEXT, 40)
}

fn fonts() -> Vec<wakey_text::Font> {
    vec![bundled::sans(), bundled::fallback()]
}

fn overlap(a: &Rect, b: &Rect) -> bool {
    a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1
}

#[test]
fn no_overlaps_and_every_word_accounted_for() {
    let w = words();
    let cloud = build_cloud(&w, &fonts(), &CloudParams::default()).unwrap();
    assert!(cloud.words.len() >= w.len() / 2, "{} of {} placed", cloud.words.len(), w.len());
    // Placed + unplaced is exactly the input, each once.
    let mut seen: Vec<String> = cloud.words.iter().map(|p| p.word.clone()).chain(cloud.unplaced.clone()).collect();
    seen.sort();
    let mut want: Vec<String> = w.iter().map(|x| x.word.clone()).collect();
    want.sort();
    assert_eq!(seen, want);
    // The ink boxes measured from the final outline (not the recorded ones) never overlap
    // and stay inside the frame.
    let wp = cloud.word_of_part();
    let pp = cloud.outline.point_parts();
    let mut boxes =
        vec![Rect::new(f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY); cloud.words.len()];
    for (p, &part) in cloud.outline.points.iter().zip(&pp) {
        let b = &mut boxes[wp[part as usize] as usize];
        *b = b.union_pt(*p);
    }
    for (i, a) in boxes.iter().enumerate() {
        assert!(a.x0 >= -1e-9 && a.y0 >= -1e-9 && a.x1 <= cloud.frame.x1 + 1e-9 && a.y1 <= cloud.frame.y1 + 1e-9);
        for (j, b) in boxes.iter().enumerate().skip(i + 1) {
            assert!(!overlap(a, b), "'{}' {a:?} overlaps '{}' {b:?}", cloud.words[i].word, cloud.words[j].word);
        }
    }
    // Heavier words are never smaller.
    for p in cloud.words.windows(2) {
        assert!(p[0].weight >= p[1].weight && p[0].size >= p[1].size);
    }
    // The default frame grows until everything fits.
    assert!(cloud.unplaced.is_empty(), "{:?}", cloud.unplaced);
    // The frame has the asked-for shape.
    assert!((cloud.frame.width() / cloud.frame.height() - 16.0 / 9.0).abs() < 1e-9);
}

#[test]
fn a_crowded_frame_reports_what_does_not_fit() {
    // Density 1 asks for a frame the size of the boxes' total area: some cannot fit.
    let p = CloudParams { density: 1.0, padding: 6.0, grow_steps: 0, ..Default::default() };
    let w = words();
    let cloud = build_cloud(&w, &fonts(), &p).unwrap();
    assert!(!cloud.unplaced.is_empty());
    assert_eq!(cloud.words.len() + cloud.unplaced.len(), w.len());
}

#[test]
fn the_seed_decides_the_layout() {
    let w = words();
    let a = build_cloud(&w, &fonts(), &CloudParams { seed: 5, ..Default::default() }).unwrap();
    let b = build_cloud(&w, &fonts(), &CloudParams { seed: 5, ..Default::default() }).unwrap();
    let c = build_cloud(&w, &fonts(), &CloudParams { seed: 6, ..Default::default() }).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.outline.points, c.outline.points);
}

fn synth_gif(name: &str) -> DecodedGif {
    let s = wakey_synth::family(name).unwrap();
    DecodedGif {
        width: s.width,
        height: s.height,
        frames: s.frames.into_iter().map(|f| Frame { rgba: f.rgba, delay_ms: f.delay_ms }).collect(),
    }
}

#[test]
fn anchors_translate_with_a_translating_character() {
    let gif = synth_gif("translate");
    let tracks: KeypointTracks = Tracker::default().keypoints(&gif).unwrap();
    let cloud = build_cloud(&words(), &fonts(), &CloudParams::default()).unwrap();
    let delays: Vec<u32> = gif.frames.iter().map(|f| f.delay_ms).collect();
    let anim = animate_anchors(&cloud, &tracks, &delays, 1.0, 2.0).unwrap();
    assert_eq!(anim.frames.len(), gif.frames.len());
    assert_eq!(anim.frames[0], cloud.outline.points);
    // The character's centre moves by the mean key point displacement; every word's
    // centre moves the same way (a translation carries every weight blend along).
    let mean = |ps: &[kurbo::Point]| {
        let n = ps.len() as f64;
        kurbo::Point::new(ps.iter().map(|p| p.x).sum::<f64>() / n, ps.iter().map(|p| p.y).sum::<f64>() / n)
    };
    let k0 = mean(&tracks.frames[0]);
    let wp = cloud.word_of_part();
    let pp = cloud.outline.point_parts();
    let mut moved_right = 0;
    let mut moved_left = 0;
    for f in 1..anim.frames.len() {
        let gif_dx = mean(&tracks.frames[f]).x - k0.x;
        for w in 0..cloud.words.len() {
            let idx: Vec<usize> = (0..pp.len()).filter(|&j| wp[pp[j] as usize] as usize == w).collect();
            let c0 = mean(&idx.iter().map(|&j| anim.frames[0][j]).collect::<Vec<_>>());
            let cf = mean(&idx.iter().map(|&j| anim.frames[f][j]).collect::<Vec<_>>());
            let dx = cf.x - c0.x;
            if gif_dx > 10.0 {
                assert!(dx > 0.0, "frame {f}: GIF moves right by {gif_dx}, '{}' by {dx}", cloud.words[w].word);
                moved_right += 1;
            } else if gif_dx < -10.0 {
                assert!(dx < 0.0, "frame {f}: GIF moves left by {gif_dx}, '{}' by {dx}", cloud.words[w].word);
                moved_left += 1;
            }
            // Rigid: every point of the word moves by the same vector.
            let d0 = anim.frames[f][idx[0]] - anim.frames[0][idx[0]];
            for &j in &idx {
                assert!(((anim.frames[f][j] - anim.frames[0][j]) - d0).hypot() < 1e-9);
            }
        }
    }
    assert!(moved_right > 0 && moved_left > 0, "the synthetic character moves both ways");
    // Motion is real: the biggest displacement is a good share of the cloud's size.
    let ink = Outline::bounds_of(&cloud.outline.points);
    let max_d = anim
        .frames
        .iter()
        .flat_map(|f| f.iter().zip(&anim.frames[0]).map(|(a, b)| (*a - *b).hypot()))
        .fold(0.0, f64::max);
    assert!(max_d > 0.05 * ink.width(), "max displacement {max_d} on a cloud {} wide", ink.width());
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let f = fonts();
    assert!(build_cloud(&[], &f, &CloudParams::default()).is_err());
    let neg = vec![WordWeight { word: "a".into(), weight: -1.0 }];
    assert!(build_cloud(&neg, &f, &CloudParams::default()).is_err());
    let p = CloudParams { min_size: 90.0, max_size: 10.0, ..Default::default() };
    assert!(build_cloud(&words(), &f, &p).is_err());
    let blank = vec![WordWeight { word: "  ".into(), weight: 1.0 }, WordWeight { word: "ok".into(), weight: 1.0 }];
    let c = build_cloud(&blank, &f, &CloudParams::default()).unwrap();
    assert_eq!(c.unplaced, vec!["  ".to_string()]);
}
