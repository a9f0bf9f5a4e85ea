//! FOMM's `KPDetector` (`modules/keypoint_detector.py` + `modules/util.py`), inference only.
//!
//! ```text
//! x (N,3,256,256) ─ AntiAliasInterpolation2d ×0.25 ─► (N,3,64,64)
//!   ─ Hourglass (DownBlock2d ×B, UpBlock2d ×B, skip concatenations) ─► feature map (N,be+3,64,64)
//!   ─ kp conv 7×7 ─► logits (N,K,58,58) ─ softmax(·/T) over H·W ─► heatmaps ─ soft-argmax ─► (N,K,2) in [-1,1]
//!   ─ jacobian conv 7×7 ─► (N,4J,58,58), weighted by each heatmap and summed ─► (N,K,2,2)
//! ```
//!
//! BatchNorm (eval mode) is folded into the preceding convolution at load time: it is
//! an affine map per channel, so this is exact up to float rounding and saves a pass.

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor, D};

use crate::FommError;

/// BatchNorm2d's default epsilon, which FOMM keeps.
const BN_EPS: f64 = 1e-5;

/// The architecture hyper-parameters of a KPDetector (FOMM's `kp_detector_params` +
/// `common_params`).
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Channel base of the hourglass: down block `k` (from 0) puts out
    /// `min(max_features, block_expansion·2^(k+1))` channels (1 to 4096).
    pub block_expansion: usize,
    /// Cap on any hourglass block's channels (1 to 8192).
    pub max_features: usize,
    /// Down (and up) blocks of the hourglass, 1 to 6.
    pub num_blocks: usize,
    /// Key points detected per image, 1 to 64.
    pub num_kp: usize,
    /// Input channels; only 3 (RGB) is supported.
    pub num_channels: usize,
    /// Softmax temperature of the heatmaps (> 0; lower is peakier).
    pub temperature: f64,
    /// Downsampling of the input before the hourglass, in (0, 1] (0.25: 256 → 64).
    pub scale_factor: f64,
    /// Whether the network also predicts a 2×2 Jacobian per key point.
    pub estimate_jacobian: bool,
    /// One Jacobian map shared by all key points instead of one per key point.
    pub single_jacobian_map: bool,
    /// Padding of the 7×7 kp and jacobian convolutions.
    pub pad: usize,
}

impl Default for Config {
    fn default() -> Self {
        Self::mgif256()
    }
}

impl Config {
    /// `config/mgif-256.yaml` of FOMM: the detector the paper used.
    pub fn mgif256() -> Self {
        Config {
            block_expansion: 32,
            max_features: 1024,
            num_blocks: 5,
            num_kp: 10,
            num_channels: 3,
            temperature: 0.1,
            scale_factor: 0.25,
            estimate_jacobian: true,
            single_jacobian_map: true,
            pad: 0,
        }
    }

    /// Reads the `config` JSON written into the safetensors metadata (by the fixture
    /// and by `scripts/fomm-to-safetensors.py`); missing keys keep the mgif-256 values.
    pub fn from_json(text: &str) -> Result<Self, FommError> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| FommError::Config(format!("the config is not JSON: {e}")))?;
        let obj = v.as_object().ok_or_else(|| FommError::Config("the config is not a JSON object".into()))?;
        let mut c = Config::mgif256();
        let uint = |k: &str, d: usize| -> Result<usize, FommError> {
            match obj.get(k) {
                None => Ok(d),
                Some(x) => x
                    .as_u64()
                    .and_then(|n| usize::try_from(n).ok())
                    .ok_or_else(|| FommError::Config(format!("\"{k}\" must be a non-negative integer, got {x}"))),
            }
        };
        let float = |k: &str, d: f64| -> Result<f64, FommError> {
            match obj.get(k) {
                None => Ok(d),
                Some(x) => x.as_f64().ok_or_else(|| FommError::Config(format!("\"{k}\" must be a number, got {x}"))),
            }
        };
        let boolean = |k: &str, d: bool| -> Result<bool, FommError> {
            match obj.get(k) {
                None => Ok(d),
                Some(x) => {
                    x.as_bool().ok_or_else(|| FommError::Config(format!("\"{k}\" must be true or false, got {x}")))
                }
            }
        };
        c.block_expansion = uint("block_expansion", c.block_expansion)?;
        c.max_features = uint("max_features", c.max_features)?;
        c.num_blocks = uint("num_blocks", c.num_blocks)?;
        c.num_kp = uint("num_kp", c.num_kp)?;
        c.num_channels = uint("num_channels", c.num_channels)?;
        c.temperature = float("temperature", c.temperature)?;
        c.scale_factor = float("scale_factor", c.scale_factor)?;
        c.estimate_jacobian = boolean("estimate_jacobian", c.estimate_jacobian)?;
        c.single_jacobian_map = boolean("single_jacobian_map", c.single_jacobian_map)?;
        c.pad = uint("pad", c.pad)?;
        c.validate()?;
        Ok(c)
    }

    /// Ranges this implementation accepts (generous around FOMM's published configs).
    pub fn validate(&self) -> Result<(), FommError> {
        let bad = |m: String| Err(FommError::Config(m));
        if !(1..=4096).contains(&self.block_expansion) || !(1..=8192).contains(&self.max_features) {
            return bad(format!(
                "block_expansion {} / max_features {} are out of range",
                self.block_expansion, self.max_features
            ));
        }
        if !(1..=6).contains(&self.num_blocks) {
            return bad(format!("num_blocks must be 1 to 6 (the input is 64×64 after ×0.25), got {}", self.num_blocks));
        }
        if !(1..=64).contains(&self.num_kp) {
            return bad(format!("num_kp must be 1 to 64, got {}", self.num_kp));
        }
        if self.num_channels != 3 {
            return bad(format!("only RGB detectors (num_channels 3) are supported, got {}", self.num_channels));
        }
        if !(self.temperature.is_finite() && self.temperature > 0.0) {
            return bad(format!("temperature must be a positive number, got {}", self.temperature));
        }
        if !(self.scale_factor.is_finite() && self.scale_factor > 0.0 && self.scale_factor <= 1.0) {
            return bad(format!("scale_factor must be in (0, 1], got {}", self.scale_factor));
        }
        if self.pad > 3 {
            return bad(format!("pad must be 0 to 3, got {}", self.pad));
        }
        Ok(())
    }

    fn down_channels(&self, i: usize) -> (usize, usize) {
        let width = |k: usize| self.max_features.min(self.block_expansion << k);
        let cin = if i == 0 { self.num_channels } else { width(i) };
        (cin, width(i + 1))
    }

    /// Up block `j` of `decoder.up_blocks` (FOMM appends them for i = B−1 down to 0).
    fn up_channels(&self, j: usize) -> (usize, usize) {
        let i = self.num_blocks - 1 - j;
        let width = |k: usize| self.max_features.min(self.block_expansion << k);
        let cin = if i == self.num_blocks - 1 { 1 } else { 2 } * width(i + 1);
        (cin, width(i))
    }

    /// Channels of the hourglass output (`Hourglass.out_filters`).
    pub fn out_filters(&self) -> usize {
        self.block_expansion + self.num_channels
    }

    fn jacobian_maps(&self) -> usize {
        if self.single_jacobian_map {
            1
        } else {
            self.num_kp
        }
    }

    /// FOMM's AntiAliasInterpolation2d rule: σ = (1/s − 1)/2, size = 2·round(4σ) + 1.
    pub fn blur_kernel_size(&self) -> usize {
        let sigma = (1.0 / self.scale_factor - 1.0) / 2.0;
        2 * round_half_even(sigma * 4.0) as usize + 1
    }

    /// Every tensor name (without prefix) and shape the detector loads, in state dict order.
    pub fn tensor_shapes(&self) -> Vec<(String, Vec<usize>)> {
        let mut v = Vec::new();
        let mut block = |name: String, cin: usize, cout: usize| {
            v.push((format!("{name}.conv.weight"), vec![cout, cin, 3, 3]));
            v.push((format!("{name}.conv.bias"), vec![cout]));
            for p in ["weight", "bias", "running_mean", "running_var"] {
                v.push((format!("{name}.norm.{p}"), vec![cout]));
            }
        };
        for i in 0..self.num_blocks {
            let (cin, cout) = self.down_channels(i);
            block(format!("predictor.encoder.down_blocks.{i}"), cin, cout);
        }
        for j in 0..self.num_blocks {
            let (cin, cout) = self.up_channels(j);
            block(format!("predictor.decoder.up_blocks.{j}"), cin, cout);
        }
        let f = self.out_filters();
        v.push(("kp.weight".into(), vec![self.num_kp, f, 7, 7]));
        v.push(("kp.bias".into(), vec![self.num_kp]));
        if self.estimate_jacobian {
            let j = 4 * self.jacobian_maps();
            v.push(("jacobian.weight".into(), vec![j, f, 7, 7]));
            v.push(("jacobian.bias".into(), vec![j]));
        }
        if self.scale_factor != 1.0 {
            let k = self.blur_kernel_size();
            v.push(("down.weight".into(), vec![self.num_channels, 1, k, k]));
        }
        v
    }
}

/// Python's `round` (half to even), which FOMM's kernel-size rule uses.
fn round_half_even(x: f64) -> f64 {
    let r = x.round();
    if (x - x.trunc()).abs() == 0.5 && r % 2.0 != 0.0 {
        r - x.signum()
    } else {
        r
    }
}

/// A 3×3 convolution with its eval-mode BatchNorm folded in.
#[derive(Debug, Clone)]
struct ConvBn {
    weight: Tensor,
    bias: Tensor,
}

impl ConvBn {
    fn load(t: &Tensors, name: &str) -> Result<Self, FommError> {
        let w = t.get(&format!("{name}.conv.weight"))?;
        let b = t.get(&format!("{name}.conv.bias"))?;
        let gamma = t.get(&format!("{name}.norm.weight"))?;
        let beta = t.get(&format!("{name}.norm.bias"))?;
        let mean = t.get(&format!("{name}.norm.running_mean"))?;
        let var = t.get(&format!("{name}.norm.running_var"))?;
        // y = γ (conv(x) + b − μ) / √(σ² + ε) + β
        let k = gamma.broadcast_div(&(var + BN_EPS)?.sqrt()?)?;
        let weight = w.broadcast_mul(&k.reshape((k.dim(0)?, 1, 1, 1))?)?;
        let bias = ((b - mean)? * &k)?.add(&beta)?;
        Ok(ConvBn { weight, bias: bias.reshape((1, bias.dim(0)?, 1, 1))? })
    }

    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        x.conv2d(&self.weight, 1, 1, 1, 1)?.broadcast_add(&self.bias)?.relu()
    }
}

/// All intermediate results of one forward pass (the fixture checks each).
#[derive(Debug, Clone)]
pub struct Forward {
    /// Anti-aliased ×scale input (N,3,h,w).
    pub down: Tensor,
    /// Hourglass output (N,out_filters,h,w).
    pub feature_map: Tensor,
    /// The kp convolution before the softmax (N,K,h',w').
    pub kp_logits: Tensor,
    /// Key points in [-1,1], x then y (N,K,2).
    pub value: Tensor,
    /// 2×2 Jacobian per key point (N,K,2,2), when the detector estimates them.
    pub jacobian: Option<Tensor>,
}

/// FOMM's key point detector with loaded weights.
#[derive(Debug, Clone)]
pub struct KpDetector {
    config: Config,
    blur: Option<Tensor>,
    down_blocks: Vec<ConvBn>,
    up_blocks: Vec<ConvBn>,
    kp_weight: Tensor,
    kp_bias: Tensor,
    jacobian: Option<(Tensor, Tensor)>,
    device: Device,
}

/// Named tensors with the checkpoint's prefix stripped.
pub(crate) struct Tensors {
    map: HashMap<String, Tensor>,
    prefix: String,
    expected: HashMap<String, Vec<usize>>,
}

impl Tensors {
    fn get(&self, name: &str) -> Result<Tensor, FommError> {
        let full = format!("{}{name}", self.prefix);
        let t =
            self.map.get(&full).ok_or_else(|| FommError::Weights(format!("the weights have no tensor \"{full}\"")))?;
        if let Some(shape) = self.expected.get(name) {
            if t.dims() != shape.as_slice() {
                return Err(FommError::Weights(format!(
                    "tensor \"{full}\" has shape {:?}, the configuration needs {shape:?}",
                    t.dims()
                )));
            }
        }
        Ok(t.to_dtype(DType::F32)?)
    }
}

impl KpDetector {
    /// Loads a detector from safetensors bytes. The hyper-parameters come from the
    /// `config` metadata entry when present, else from [`Config::mgif256`]. Tensor
    /// names are the `kp_detector` state dict's, optionally under one prefix
    /// (`weights.` or `kp_detector.`).
    pub fn from_safetensors(bytes: &[u8]) -> Result<Self, FommError> {
        let (_, meta) = safetensors::SafeTensors::read_metadata(bytes)
            .map_err(|e| FommError::Weights(format!("not a safetensors file: {e}")))?;
        let config = match meta.metadata().as_ref().and_then(|m| m.get("config")) {
            Some(c) => Config::from_json(c)?,
            None => Config::mgif256(),
        };
        let map = candle_core::safetensors::load_buffer(bytes, &Device::Cpu)
            .map_err(|e| FommError::Weights(format!("cannot read the safetensors tensors: {e}")))?;
        Self::from_tensors(config, map)
    }

    /// Builds a detector from named tensors (see [`Config::tensor_shapes`]).
    pub fn from_tensors(config: Config, map: HashMap<String, Tensor>) -> Result<Self, FommError> {
        config.validate()?;
        let prefix = ["", "weights.", "kp_detector."]
            .into_iter()
            .find(|p| map.contains_key(&format!("{p}kp.weight")))
            .ok_or_else(|| {
                FommError::Weights("no \"kp.weight\" tensor: this is not a FOMM kp_detector state dict".into())
            })?
            .to_string();
        let expected: HashMap<String, Vec<usize>> = config.tensor_shapes().into_iter().collect();
        let t = Tensors { map, prefix, expected };
        let down_blocks = (0..config.num_blocks)
            .map(|i| ConvBn::load(&t, &format!("predictor.encoder.down_blocks.{i}")))
            .collect::<Result<Vec<_>, _>>()?;
        let up_blocks = (0..config.num_blocks)
            .map(|j| ConvBn::load(&t, &format!("predictor.decoder.up_blocks.{j}")))
            .collect::<Result<Vec<_>, _>>()?;
        let kp_weight = t.get("kp.weight")?;
        let kp_bias = t.get("kp.bias")?.reshape((1, config.num_kp, 1, 1))?;
        let jacobian = if config.estimate_jacobian {
            let w = t.get("jacobian.weight")?;
            let b = t.get("jacobian.bias")?;
            let n = b.dim(0)?;
            Some((w, b.reshape((1, n, 1, 1))?))
        } else {
            None
        };
        let blur = if config.scale_factor != 1.0 {
            // The checkpoint stores the kernel as a buffer; it is the rule's, but the
            // stored one is what the original ran with.
            Some(match t.get("down.weight") {
                Ok(w) => w,
                Err(_) if !t.map.contains_key(&format!("{}down.weight", t.prefix)) => {
                    blur_kernel(&config, &Device::Cpu)?
                }
                Err(e) => return Err(e),
            })
        } else {
            None
        };
        for (name, w) in [("kp", &kp_weight)].into_iter().chain(jacobian.as_ref().map(|(w, _)| ("jacobian", w))) {
            if w.flatten_all()?.to_vec1::<f32>()?.iter().any(|v| !v.is_finite()) {
                return Err(FommError::Weights(format!("the {name} weights contain NaN or infinity")));
            }
        }
        Ok(KpDetector { config, blur, down_blocks, up_blocks, kp_weight, kp_bias, jacobian, device: Device::Cpu })
    }

    /// The architecture the weights were loaded for.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The device the tensors live on (always the CPU).
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Runs the detector on a batch of RGB images with values in 0..=1, NCHW. FOMM's detectors
    /// are trained on 256×256; the size after downsampling must be divisible by 2^B.
    pub fn forward(&self, x: &Tensor) -> Result<Forward, FommError> {
        let c = &self.config;
        let (n, ch, h, w) = x.dims4().map_err(|_| FommError::Input(format!("expected NCHW, got {:?}", x.dims())))?;
        if ch != c.num_channels {
            return Err(FommError::Input(format!("expected {} channels, got {ch}", c.num_channels)));
        }
        let x = x.to_dtype(DType::F32)?;
        let down = match &self.blur {
            Some(k) => anti_alias_downsample(&x, k, c.scale_factor)?,
            None => x,
        };
        let (_, _, dh, dw) = down.dims4()?;
        let m = 1usize << c.num_blocks;
        if n == 0 || dh % m != 0 || dw % m != 0 || dh / m == 0 || dw / m == 0 {
            return Err(FommError::Input(format!(
                "a {w}×{h} input gives {dw}×{dh} after downsampling, which {} blocks cannot halve {} times",
                c.num_blocks, c.num_blocks
            )));
        }
        // Hourglass: Encoder keeps every block's output, Decoder pops them as skips.
        let mut outs = vec![down.clone()];
        for b in &self.down_blocks {
            let y = b.forward(outs.last().expect("non-empty"))?.avg_pool2d(2)?;
            outs.push(y);
        }
        let mut out = outs.pop().expect("non-empty");
        for b in &self.up_blocks {
            let (_, _, uh, uw) = out.dims4()?;
            out = b.forward(&out.upsample_nearest2d(uh * 2, uw * 2)?)?;
            let skip = outs.pop().expect("one skip per up block");
            out = Tensor::cat(&[&out, &skip], 1)?;
        }
        let feature_map = out;
        let pad = c.pad;
        let kp_logits = feature_map.conv2d(&self.kp_weight, pad, 1, 1, 1)?.broadcast_add(&self.kp_bias)?;
        let (_, k, hh, hw) = kp_logits.dims4()?;
        let flat = (kp_logits.reshape((n, k, hh * hw))? / c.temperature)?;
        let max = flat.max_keepdim(D::Minus1)?;
        let e = flat.broadcast_sub(&max)?.exp()?;
        let heat = e.broadcast_div(&e.sum_keepdim(D::Minus1)?)?;
        // Soft-argmax against make_coordinate_grid: x = 2 j/(w−1) − 1, y likewise.
        let grid = coordinate_grid(hh, hw, &self.device)?;
        let value = heat.reshape((n * k, hh * hw))?.matmul(&grid)?.reshape((n, k, 2))?;
        let jacobian = match &self.jacobian {
            None => None,
            Some((jw, jb)) => {
                let maps = feature_map.conv2d(jw, pad, 1, 1, 1)?.broadcast_add(jb)?;
                let jm = c.jacobian_maps();
                let maps = maps.reshape((n, jm, 4, hh * hw))?;
                let jac = if jm == 1 {
                    // Σ_p heat[k,p] · map[c,p] for all k at once.
                    heat.matmul(&maps.squeeze(1)?.transpose(1, 2)?.contiguous()?)?
                } else {
                    heat.unsqueeze(2)?.broadcast_mul(&maps)?.sum(D::Minus1)?
                };
                Some(jac.reshape((n, k, 2, 2))?)
            }
        };
        Ok(Forward { down, feature_map, kp_logits, value, jacobian })
    }
}

/// AntiAliasInterpolation2d: zero pad (ka, kb), depthwise Gaussian, keep every
/// (1/scale)-th pixel. A stride-(1/scale) convolution computes exactly those pixels.
fn anti_alias_downsample(x: &Tensor, kernel: &Tensor, scale: f64) -> candle_core::Result<Tensor> {
    let size = kernel.dim(3)?;
    let ka = size / 2;
    let kb = if size % 2 == 0 { ka - 1 } else { ka };
    let stride = (1.0 / scale) as usize;
    let padded = x.pad_with_zeros(2, ka, kb)?.pad_with_zeros(3, ka, kb)?;
    let groups = x.dim(1)?;
    padded.conv2d(kernel, 0, stride.max(1), 1, groups)
}

/// FOMM's Gaussian kernel for AntiAliasInterpolation2d, (C,1,k,k), summing to 1.
pub fn blur_kernel(config: &Config, device: &Device) -> candle_core::Result<Tensor> {
    let sigma = (1.0 / config.scale_factor - 1.0) / 2.0;
    let size = config.blur_kernel_size();
    let mean = (size as f64 - 1.0) / 2.0;
    let g: Vec<f64> = (0..size).map(|i| (-((i as f64 - mean).powi(2)) / (2.0 * sigma * sigma)).exp()).collect();
    let mut k: Vec<f32> = Vec::with_capacity(size * size);
    for a in &g {
        for b in &g {
            k.push((a * b) as f32);
        }
    }
    let sum: f32 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= sum);
    let one = Tensor::from_vec(k, (1, 1, size, size), device)?;
    one.repeat((config.num_channels, 1, 1, 1))
}

/// (h·w, 2) grid of make_coordinate_grid, x then y, row-major over (y, x).
fn coordinate_grid(h: usize, w: usize, device: &Device) -> candle_core::Result<Tensor> {
    let norm = |i: usize, n: usize| if n > 1 { 2.0 * (i as f32 / (n - 1) as f32) - 1.0 } else { f32::NAN };
    let mut g = Vec::with_capacity(h * w * 2);
    for y in 0..h {
        for x in 0..w {
            g.push(norm(x, w));
            g.push(norm(y, h));
        }
    }
    Tensor::from_vec(g, (h * w, 2), device)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_rounding_and_kernel_size() {
        assert_eq!(round_half_even(2.5), 2.0);
        assert_eq!(round_half_even(3.5), 4.0);
        assert_eq!(round_half_even(6.0), 6.0);
        assert_eq!(Config::mgif256().blur_kernel_size(), 13);
        let half = Config { scale_factor: 0.5, ..Config::mgif256() };
        // σ = 0.5, 4σ = 2 → 5.
        assert_eq!(half.blur_kernel_size(), 5);
    }

    #[test]
    fn config_json_keeps_defaults_and_rejects_nonsense() {
        let c = Config::from_json(r#"{"block_expansion": 4, "max_features": 32}"#).unwrap();
        assert_eq!((c.block_expansion, c.max_features, c.num_kp), (4, 32, 10));
        assert!(Config::from_json(r#"{"num_kp": 0}"#).is_err());
        assert!(Config::from_json(r#"{"temperature": "hot"}"#).is_err());
        assert!(Config::from_json("[1]").is_err());
    }
}
