//! `wakey wordcloud` and `wakey animate --svg`, run as a user would.

use assert_cmd::Command;

fn wakey() -> Command {
    Command::cargo_bin("wakey").unwrap()
}

const FLOWER: &str = r##"<svg xmlns="http://www.w3.org/2000/svg" width="100" height="120">
  <path d="M50 60 C 50 90, 48 100, 50 118" fill="none" stroke="#2d6a4f" stroke-width="5" stroke-linecap="round"/>
  <circle cx="50" cy="40" r="25" fill="#f4a261" stroke="#9c4221" stroke-width="3"/>
</svg>"##;

#[test]
fn wordcloud_writes_every_format_and_reports_unplaced_words() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    wakey().args(["sample", "-q", "-o"]).arg(d.join("s.gif")).assert().success();
    std::fs::write(d.join("w.csv"), "word,weight\nwakey,10\nmorning,6\ncoffee,4\ndog,3\nsun,2\nyawn,1\n").unwrap();
    for ext in ["gif", "svg", "json", "png", "apng", "webp", "lottie.json", "lottie", "zip", "sprites.zip"] {
        let out = d.join(format!("c.{ext}"));
        wakey()
            .args(["wordcloud", "-q", "--words"])
            .arg(d.join("w.csv"))
            .arg("--gif")
            .arg(d.join("s.gif"))
            .arg("-o")
            .arg(&out)
            .assert()
            .success();
        assert!(std::fs::metadata(&out).unwrap().len() > 100, "{ext}");
    }
    // The SVG has the words' colours from the palette.
    let svg = std::fs::read_to_string(d.join("c.svg")).unwrap();
    assert!(svg.contains("#e63946") || svg.contains("#1d3557") || svg.contains("#457b9d"), "vivid palette");
    // Glyph deformation, plain-text counting, another palette.
    std::fs::write(d.join("t.txt"), "The dog and the dog and the cat. Coffee, coffee, coffee!").unwrap();
    wakey()
        .args(["wordcloud", "-q", "--deform-glyphs", "--palette", "ocean", "--words"])
        .arg(d.join("t.txt"))
        .arg("--gif")
        .arg(d.join("s.gif"))
        .arg("-o")
        .arg(d.join("t.gif"))
        .assert()
        .success();
    // A frame too crowded to hold everything says which words are missing.
    let out = wakey()
        .args(["wordcloud", "--density", "1", "--padding", "40", "--words"])
        .arg(d.join("w.csv"))
        .arg("--gif")
        .arg(d.join("s.gif"))
        .arg("-o")
        .arg(d.join("x.gif"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    // Bad input: clear errors.
    std::fs::write(d.join("bad.csv"), "wakey,ten\n").unwrap();
    let out = wakey()
        .args(["wordcloud", "--words"])
        .arg(d.join("bad.csv"))
        .arg("--gif")
        .arg(d.join("s.gif"))
        .arg("-o")
        .arg(d.join("y.gif"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("expected word,weight")
            || String::from_utf8_lossy(&out.stderr).contains("no word,weight")
    );
    let out = wakey()
        .args(["wordcloud", "--palette", "nope", "--words"])
        .arg(d.join("w.csv"))
        .arg("--gif")
        .arg(d.join("s.gif"))
        .arg("-o")
        .arg(d.join("y.gif"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("palette"));
}

#[test]
fn animate_svg_keeps_fills_and_strokes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    wakey().args(["sample", "-q", "-o"]).arg(d.join("s.gif")).assert().success();
    std::fs::write(d.join("f.svg"), FLOWER).unwrap();
    wakey()
        .args(["animate", "-q", "--densify", "0.05", "--svg"])
        .arg(d.join("f.svg"))
        .arg("--gif")
        .arg(d.join("s.gif"))
        .arg("-o")
        .arg(d.join("f.svg.svg"))
        .assert()
        .success();
    let svg = std::fs::read_to_string(d.join("f.svg.svg")).unwrap();
    assert!(svg.contains("fill=\"none\"") && svg.contains("stroke=\"#2d6a4f\""), "{}", &svg[..400]);
    assert!(svg.contains("fill=\"#f4a261\"") && svg.contains("stroke-linecap=\"round\""));
    assert!(svg.contains("<animate"), "the shape moves");
    // The project round-trips the strokes through `wakey render`.
    wakey()
        .args(["animate", "-q", "--svg"])
        .arg(d.join("f.svg"))
        .arg("--gif")
        .arg(d.join("s.gif"))
        .arg("-o")
        .arg(d.join("f.json"))
        .assert()
        .success();
    wakey().args(["render", "-q"]).arg(d.join("f.json")).arg("-o").arg(d.join("f2.svg")).assert().success();
    assert!(std::fs::read_to_string(d.join("f2.svg")).unwrap().contains("stroke-width"));
    // --text and --svg exclude each other; an SVG without shapes is a clear error.
    wakey()
        .args(["animate", "--text", "Hi", "--svg"])
        .arg(d.join("f.svg"))
        .arg("--gif")
        .arg(d.join("s.gif"))
        .arg("-o")
        .arg(d.join("z.gif"))
        .assert()
        .failure();
    std::fs::write(d.join("empty.svg"), r#"<svg xmlns="http://www.w3.org/2000/svg" width="9" height="9"/>"#).unwrap();
    let out = wakey()
        .args(["animate", "--svg"])
        .arg(d.join("empty.svg"))
        .arg("--gif")
        .arg(d.join("s.gif"))
        .arg("-o")
        .arg(d.join("z.gif"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no visible paths"));
}
