//! `--detector` on `keypoints` and `animate`, run as a user would.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

fn wakey() -> Command {
    Command::cargo_bin("wakey").unwrap()
}

fn sample(dir: &Path) -> PathBuf {
    let gif = dir.join("s.gif");
    wakey().args(["sample", "-q", "-o"]).arg(&gif).assert().success();
    gif
}

#[test]
fn weights_without_fomm_and_bad_weights_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    let out = wakey()
        .args(["keypoints", "--weights", "kp.safetensors", "-o"])
        .arg(dir.path().join("k.json"))
        .arg("--gif")
        .arg(&gif)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--weights is for --detector fomm"));
    let junk = dir.path().join("junk.safetensors");
    std::fs::write(&junk, b"not weights").unwrap();
    for cmd in ["keypoints", "animate"] {
        let mut c = wakey();
        c.arg(cmd).arg("--gif").arg(&gif).args(["--detector", "fomm", "--weights"]).arg(&junk).arg("-o");
        if cmd == "animate" {
            c.arg(dir.path().join("a.gif")).args(["--text", "Hi"]);
        } else {
            c.arg(dir.path().join("k.json"));
        }
        let out = c.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{cmd}");
        assert!(!err.contains("panicked"), "{err}");
        if cfg!(feature = "fomm") {
            assert!(err.contains("cannot load the FOMM weights") && err.contains("junk.safetensors"), "{err}");
        } else {
            assert!(err.contains("--features fomm"), "{err}");
        }
    }
}

/// The fixture's tiny detector (random weights) drives the whole path.
#[cfg(feature = "fomm")]
#[test]
fn fomm_keypoints_and_animation_with_the_tiny_detector() {
    let weights =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/fomm/fomm-kp-detector-tiny.safetensors");
    if !weights.exists() {
        eprintln!("skipped: {} is not here", weights.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let gif = sample(dir.path());
    let kp = dir.path().join("kp.json");
    wakey()
        .args(["keypoints", "-q", "--detector", "fomm", "--weights"])
        .arg(&weights)
        .arg("--gif")
        .arg(&gif)
        .arg("-o")
        .arg(&kp)
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&kp).unwrap()).unwrap();
    let frames = v["keypoints"].as_array().unwrap();
    assert_eq!(frames[0].as_array().unwrap().len(), 10);
    assert_eq!(v["jacobian"].as_array().unwrap().len(), frames.len());
    // The key points are inside the GIF and not all the same.
    let w = v["width"].as_f64().unwrap();
    let xs: Vec<f64> = frames[0].as_array().unwrap().iter().map(|p| p[0].as_f64().unwrap()).collect();
    assert!(xs.iter().all(|&x| (0.0..=w).contains(&x)));
    assert!(xs.iter().any(|&x| (x - xs[0]).abs() > 1e-3));
    for mode in ["relative", "absolute"] {
        let out = dir.path().join(format!("{mode}.json"));
        wakey()
            .args(["animate", "-q", "--text", "Hi", "--detector", "fomm", "--mode", mode, "--weights"])
            .arg(&weights)
            .arg("--gif")
            .arg(&gif)
            .arg("-o")
            .arg(&out)
            .assert()
            .success();
        let p: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(p["animation"]["frames"].as_array().unwrap().len(), frames.len());
    }
}
