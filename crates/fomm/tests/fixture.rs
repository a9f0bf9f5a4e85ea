//! Number for number against the original FOMM KPDetector (../shared/data/fomm) and a
//! shape check of the full-size mgif-256 configuration.

use std::collections::HashMap;
use std::path::PathBuf;

use candle_core::{DType, Device, Tensor};
use wakey_fomm::{blur_kernel, Config, KpDetector};

fn data(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/fomm").join(name);
    p.exists().then_some(p)
}

fn max_abs_diff(a: &Tensor, b: &Tensor) -> f32 {
    assert_eq!(a.dims(), b.dims(), "shapes differ");
    (a - b).unwrap().abs().unwrap().flatten_all().unwrap().max(0).unwrap().to_scalar::<f32>().unwrap()
}

#[test]
fn every_intermediate_matches_the_original_within_1e_4() {
    let Some(path) = data("fomm-kp-detector-tiny.safetensors") else {
        eprintln!("skipped: ../shared/data/fomm/fomm-kp-detector-tiny.safetensors is not here");
        return;
    };
    let bytes = std::fs::read(&path).unwrap();
    let det = KpDetector::from_safetensors(&bytes).unwrap();
    // The tiny configuration comes from the file's metadata, not the mgif defaults.
    assert_eq!((det.config().block_expansion, det.config().max_features), (4, 32));
    let t = candle_core::safetensors::load_buffer(&bytes, &Device::Cpu).unwrap();
    let input = &t["input"];
    let f = det.forward(input).unwrap();
    let checks = [
        ("expected.down", &f.down),
        ("expected.feature_map", &f.feature_map),
        ("expected.kp_logits", &f.kp_logits),
        ("expected.value", &f.value),
        ("expected.jacobian", f.jacobian.as_ref().expect("the fixture estimates Jacobians")),
    ];
    for (name, ours) in checks {
        let want = &t[name];
        let d = max_abs_diff(ours, want);
        let scale = want.abs().unwrap().flatten_all().unwrap().max(0).unwrap().to_scalar::<f32>().unwrap();
        eprintln!("{name}: max |Δ| = {d:.2e} (max |value| {scale:.3})");
        assert!(d <= 1e-4, "{name} differs by {d}");
    }
    // The blur matters: plain every-4th-pixel subsampling is far from it.
    let pick = Tensor::ones((3, 1, 1, 1), DType::F32, &Device::Cpu).unwrap();
    let naive = input.conv2d(&pick, 0, 4, 1, 3).unwrap();
    assert!(max_abs_diff(&naive, &t["expected.down"]) > 1e-2);
    // The key points are not trivially the centre: the test would catch a wrong grid.
    let v = f.value.flatten_all().unwrap().abs().unwrap().max(0).unwrap().to_scalar::<f32>().unwrap();
    assert!(v > 0.05, "key points all at the centre ({v})");
    // The two frames differ, so batching does not mix them up.
    let v0 = f.value.get(0).unwrap();
    let v1 = f.value.get(1).unwrap();
    assert!(max_abs_diff(&v0, &v1) > 1e-3);
    // The stored blur kernel is FOMM's rule.
    let k = blur_kernel(det.config(), &Device::Cpu).unwrap();
    assert!(max_abs_diff(&k, &t["weights.down.weight"]) < 1e-7);
}

#[test]
fn the_full_size_configuration_matches_the_real_checkpoint_shapes() {
    let Some(path) = data("mgif-256-kp_detector-state-dict-shapes.json") else {
        eprintln!("skipped: ../shared/data/fomm/mgif-256-kp_detector-state-dict-shapes.json is not here");
        return;
    };
    let listed: HashMap<String, Vec<usize>> = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let c = Config::mgif256();
    let ours = c.tensor_shapes();
    for (name, shape) in &ours {
        assert_eq!(listed.get(name), Some(shape), "{name}");
    }
    // Everything the checkpoint has is loaded, except BatchNorm's training counters.
    let ours: HashMap<_, _> = ours.into_iter().collect();
    for name in listed.keys() {
        assert!(ours.contains_key(name) || name.ends_with("num_batches_tracked"), "{name} is not loaded");
    }
    // And a detector really builds from tensors of exactly those shapes.
    let tensors: HashMap<String, Tensor> = listed
        .iter()
        .filter(|(n, _)| !n.ends_with("num_batches_tracked"))
        .map(|(n, s)| {
            let t = if n.ends_with("running_var") || n.ends_with("norm.weight") {
                Tensor::ones(s.as_slice(), DType::F32, &Device::Cpu)
            } else {
                Tensor::zeros(s.as_slice(), DType::F32, &Device::Cpu)
            };
            (n.clone(), t.unwrap())
        })
        .collect();
    let det = KpDetector::from_tensors(c.clone(), tensors.clone()).unwrap();
    assert_eq!(det.config().out_filters(), 35);
    // A tensor of the wrong shape is refused with its name.
    let mut bad = tensors;
    bad.insert("kp.weight".into(), Tensor::zeros((10, 34, 7, 7), DType::F32, &Device::Cpu).unwrap());
    let e = KpDetector::from_tensors(c, bad).unwrap_err().to_string();
    assert!(e.contains("kp.weight") && e.contains("[10, 34, 7, 7]"), "{e}");
}
