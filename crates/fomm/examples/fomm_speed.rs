//! Median CPU time per 256×256 frame of the full-size (mgif-256) detector, with random
//! weights of the real shapes (speed does not depend on the values).
//!
//! cargo run --release -p wakey-fomm --example fomm_speed [-- RUNS]

use std::collections::HashMap;
use std::time::Instant;

use candle_core::{DType, Device, Tensor};
use wakey_fomm::{Config, FommDetector, KpDetector};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = std::env::args().nth(1).map(|s| s.parse()).transpose()?.unwrap_or(7);
    let c = Config::mgif256();
    let dev = Device::Cpu;
    let mut t = HashMap::new();
    for (name, shape) in c.tensor_shapes() {
        let v = if name.ends_with("running_var") || name.ends_with("norm.weight") {
            Tensor::ones(shape.as_slice(), DType::F32, &dev)?
        } else if name.ends_with("conv.weight") || name.starts_with("kp.") || name.starts_with("jacobian.") {
            let fan_in: usize = shape.iter().skip(1).product::<usize>().max(1);
            (Tensor::randn(0f32, 1f32, shape.as_slice(), &dev)? * (2.0 / fan_in as f64).sqrt())?
        } else {
            Tensor::zeros(shape.as_slice(), DType::F32, &dev)?
        };
        t.insert(name, v);
    }
    t.remove("down.weight");
    let model = KpDetector::from_tensors(c, t)?;
    let (w, h) = (256u32, 256u32);
    let frame: Vec<u8> = (0..w * h * 4).map(|i| (i * 37 % 251) as u8).collect();
    println!("FOMM KPDetector (mgif-256: block_expansion 32, max_features 1024, 5 blocks, 10 kp), CPU");
    println!("threads: {}", std::thread::available_parallelism().map_or(1, |n| n.get()));
    for batch in [1usize, 4] {
        let mut det = FommDetector::new(model.clone());
        det.batch = batch;
        let images: Vec<(&[u8], u32, u32)> = (0..batch).map(|_| (frame.as_slice(), w, h)).collect();
        det.detect_many(&images)?; // warm-up
        let mut ms: Vec<f64> = (0..runs)
            .map(|_| {
                let t0 = Instant::now();
                det.detect_many(&images).expect("detect");
                t0.elapsed().as_secs_f64() * 1000.0 / batch as f64
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        println!(
            "batch {batch}: median {:.1} ms per frame (min {:.1}, max {:.1}, {runs} runs)",
            ms[ms.len() / 2],
            ms[0],
            ms[ms.len() - 1]
        );
    }
    Ok(())
}
