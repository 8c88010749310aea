//! Small neural-network plumbing over candle: seeded parameter creation (candle's CPU RNG
//! cannot be seeded), layers, AdamW with saveable state (candle's keeps its moments
//! private, so a resumed run could not continue bit for bit), global-norm gradient
//! clipping through the `GradStore`, and the Gaussian log-density candle lacks.

use candle_core::backprop::GradStore;
use candle_core::{DType, Device, Tensor, Var, D};
use candle_nn::Module;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeMap, HashMap};

pub type Result<T> = candle_core::Result<T>;

/// Creates the parameters of a model in construction order: freshly initialised from a
/// seeded stream, or taken from a loaded checkpoint (checking names and shapes).
pub struct Builder {
    prefix: Vec<String>,
    rng: ChaCha8Rng,
    loaded: Option<HashMap<String, Tensor>>,
    vars: BTreeMap<String, Var>,
    /// Problems found while loading (missing names, wrong shapes).
    pub errors: Vec<String>,
    device: Device,
}

impl Builder {
    pub fn init(seed: u64) -> Self {
        Builder {
            prefix: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            loaded: None,
            vars: BTreeMap::new(),
            errors: Vec::new(),
            device: Device::Cpu,
        }
    }
    pub fn from_tensors(tensors: HashMap<String, Tensor>) -> Self {
        let mut b = Builder::init(0);
        b.loaded = Some(tensors);
        b
    }
    pub fn push(&mut self, name: &str) -> &mut Self {
        self.prefix.push(name.to_string());
        self
    }
    pub fn pop(&mut self) {
        self.prefix.pop();
    }
    fn full(&self, name: &str) -> String {
        let mut s = self.prefix.join(".");
        if !s.is_empty() {
            s.push('.');
        }
        s.push_str(name);
        s
    }

    /// A parameter of `shape`, initialised by `init` (uniform with the given bound,
    /// or a constant).
    pub fn param(&mut self, name: &str, shape: &[usize], init: Init) -> Result<Tensor> {
        let full = self.full(name);
        let n: usize = shape.iter().product();
        // Always draw, so that the stream (and every later parameter) does not depend on
        // whether this one was loaded.
        let values: Vec<f32> = match init {
            Init::Uniform(b) => (0..n).map(|_| self.rng.random_range(-b..=b)).collect(),
            Init::Const(c) => vec![c; n],
        };
        let fresh = Tensor::from_vec(values, shape, &self.device)?;
        let t = match self.loaded.as_mut().map(|m| m.remove(&full)) {
            None => fresh,
            Some(Some(t)) => {
                if t.dims() != shape || t.dtype() != DType::F32 {
                    self.errors.push(format!(
                        "`{full}` has shape {:?} ({:?}), expected {shape:?} (F32)",
                        t.dims(),
                        t.dtype()
                    ));
                    fresh
                } else {
                    t
                }
            }
            Some(None) => {
                self.errors.push(format!("`{full}` is missing"));
                fresh
            }
        };
        let var = Var::from_tensor(&t)?;
        let out = var.as_tensor().clone();
        if self.vars.insert(full.clone(), var).is_some() {
            candle_core::bail!("parameter `{full}` created twice");
        }
        Ok(out)
    }

    /// Finishes: every loaded tensor must have been used.
    pub fn finish(mut self) -> (BTreeMap<String, Var>, Vec<String>) {
        if let Some(rest) = self.loaded.take() {
            let mut rest: Vec<_> = rest.into_keys().collect();
            rest.sort();
            for k in rest {
                self.errors.push(format!("unexpected tensor `{k}`"));
            }
        }
        (self.vars, self.errors)
    }
}

#[derive(Clone, Copy, Debug)]
pub enum Init {
    Uniform(f32),
    Const(f32),
}

/// `y = x W^T + b`, PyTorch's default initialisation (uniform ±1/sqrt(fan_in)).
#[derive(Clone, Debug)]
pub struct Lin(candle_nn::Linear);

impl Lin {
    pub fn new(
        b: &mut Builder,
        name: &str,
        fan_in: usize,
        fan_out: usize,
        bias: bool,
    ) -> Result<Self> {
        let bound = 1.0 / (fan_in.max(1) as f32).sqrt();
        b.push(name);
        let w = b.param("weight", &[fan_out, fan_in], Init::Uniform(bound))?;
        let bias = if bias {
            Some(b.param("bias", &[fan_out], Init::Uniform(bound))?)
        } else {
            None
        };
        b.pop();
        Ok(Lin(candle_nn::Linear::new(w, bias)))
    }
    /// A linear layer with zero weights (for output heads that should start at the mean).
    pub fn zeros(b: &mut Builder, name: &str, fan_in: usize, fan_out: usize) -> Result<Self> {
        b.push(name);
        let w = b.param("weight", &[fan_out, fan_in], Init::Const(0.0))?;
        let bias = b.param("bias", &[fan_out], Init::Const(0.0))?;
        b.pop();
        Ok(Lin(candle_nn::Linear::new(w, Some(bias))))
    }
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        self.0.forward(x)
    }
}

/// LayerNorm over the last dimension, written with differentiable primitives: candle-nn's
/// `LayerNorm::forward` dispatches contiguous inputs to a fused op that has no backward
/// pass, which silently stops every gradient below it.
#[derive(Clone, Debug)]
pub struct Ln {
    weight: Tensor,
    bias: Tensor,
    eps: f64,
}

impl Ln {
    pub fn new(b: &mut Builder, name: &str, dim: usize) -> Result<Self> {
        b.push(name);
        let weight = b.param("weight", &[dim], Init::Const(1.0))?;
        let bias = b.param("bias", &[dim], Init::Const(0.0))?;
        b.pop();
        Ok(Ln {
            weight,
            bias,
            eps: 1e-5,
        })
    }
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let n = x.dim(D::Minus1)? as f64;
        let centred = x.broadcast_sub(&(x.sum_keepdim(D::Minus1)? / n)?)?;
        let var = (centred.sqr()?.sum_keepdim(D::Minus1)? / n)?;
        let normed = centred.broadcast_div(&(var + self.eps)?.sqrt()?)?;
        normed
            .broadcast_mul(&self.weight)?
            .broadcast_add(&self.bias)
    }
}

/// Global L2 norm of the gradients of `vars`; scales them in place so that the norm is at
/// most `max_norm`. Returns the norm before clipping. Vars are visited in name order, so
/// the floating-point sum is reproducible.
pub fn clip_grad_norm(
    grads: &mut GradStore,
    vars: &BTreeMap<String, Var>,
    max_norm: f64,
) -> Result<f64> {
    let mut sq = 0f64;
    for v in vars.values() {
        if let Some(g) = grads.get(v.as_tensor()) {
            sq += g.sqr()?.sum_all()?.to_scalar::<f32>()? as f64;
        }
    }
    let norm = sq.sqrt();
    if max_norm > 0.0 && norm > max_norm && norm.is_finite() {
        let scale = max_norm / (norm + 1e-6);
        for v in vars.values() {
            if let Some(g) = grads.remove(v.as_tensor()) {
                grads.insert(v.as_tensor(), (g * scale)?);
            }
        }
    }
    Ok(norm)
}

/// AdamW (decoupled weight decay), the same update as candle-nn's, with state that can be
/// saved and restored.
pub struct AdamW {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    pub weight_decay: f64,
    pub step_t: u64,
    vars: BTreeMap<String, Var>,
    m: BTreeMap<String, Tensor>,
    v: BTreeMap<String, Tensor>,
}

impl AdamW {
    pub fn new(vars: BTreeMap<String, Var>, lr: f64, weight_decay: f64) -> Result<Self> {
        let mut m = BTreeMap::new();
        let mut v = BTreeMap::new();
        for (k, var) in &vars {
            m.insert(k.clone(), var.as_tensor().zeros_like()?);
            v.insert(k.clone(), var.as_tensor().zeros_like()?);
        }
        Ok(AdamW {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay,
            step_t: 0,
            vars,
            m,
            v,
        })
    }
    pub fn vars(&self) -> &BTreeMap<String, Var> {
        &self.vars
    }
    pub fn step(&mut self, grads: &GradStore) -> Result<()> {
        self.step_t += 1;
        let t = self.step_t as i32;
        let scale_m = 1.0 / (1.0 - self.beta1.powi(t));
        let scale_v = 1.0 / (1.0 - self.beta2.powi(t));
        for (k, var) in &self.vars {
            let Some(g) = grads.get(var.as_tensor()) else {
                continue;
            };
            let m = self.m.get_mut(k).expect("moment exists for every var");
            let v = self.v.get_mut(k).expect("moment exists for every var");
            let next_m = ((&*m * self.beta1)? + (g * (1.0 - self.beta1))?)?;
            let next_v = ((&*v * self.beta2)? + (g.sqr()? * (1.0 - self.beta2))?)?;
            let m_hat = (&next_m * scale_m)?;
            let v_hat = (&next_v * scale_v)?;
            let theta = (var.as_tensor() * (1.0 - self.lr * self.weight_decay))?;
            let upd = (m_hat / (v_hat.sqrt()? + self.eps)?)?;
            var.set(&(theta - (upd * self.lr)?)?)?;
            *m = next_m;
            *v = next_v;
        }
        Ok(())
    }
    /// The moments, keyed `m.<param>` / `v.<param>`.
    pub fn state_tensors(&self, prefix: &str) -> HashMap<String, Tensor> {
        let mut out = HashMap::new();
        for (k, t) in &self.m {
            out.insert(format!("{prefix}m.{k}"), t.clone());
        }
        for (k, t) in &self.v {
            out.insert(format!("{prefix}v.{k}"), t.clone());
        }
        out
    }
    /// Restores moments saved by [`AdamW::state_tensors`]; returns what did not match.
    pub fn load_state(
        &mut self,
        prefix: &str,
        tensors: &HashMap<String, Tensor>,
        step_t: u64,
    ) -> Vec<String> {
        let mut errors = Vec::new();
        for (which, map) in [("m", &mut self.m), ("v", &mut self.v)] {
            for (k, slot) in map.iter_mut() {
                let key = format!("{prefix}{which}.{k}");
                match tensors.get(&key) {
                    Some(t) if t.dims() == slot.dims() => *slot = t.clone(),
                    Some(t) => errors.push(format!(
                        "optimizer state `{key}` has shape {:?}, expected {:?}",
                        t.dims(),
                        slot.dims()
                    )),
                    None => errors.push(format!("optimizer state `{key}` is missing")),
                }
            }
        }
        self.step_t = step_t;
        errors
    }
}

/// Log-density of `x` under a diagonal Gaussian, summed over the last dimension.
/// Shapes: `x`, `mean` `(B, n)`; `log_std` `(n)`.
pub fn gaussian_log_prob(x: &Tensor, mean: &Tensor, log_std: &Tensor) -> Result<Tensor> {
    let inv_var = (log_std * -2.0)?.exp()?;
    let z2 = (x - mean)?.sqr()?.broadcast_mul(&inv_var)?;
    let n = x.dim(D::Minus1)? as f64;
    let norm = (log_std.sum_all()? * 2.0)?.affine(1.0, n * (2.0 * std::f64::consts::PI).ln())?;
    z2.sum(D::Minus1)?.broadcast_add(&norm)? * -0.5
}

/// Weighted cross-entropy: `-Σ_i w_i log softmax(logits_i)[y_i] / Σ_i w_i`.
/// `targets` is one-hot `(B, C)`, `weights` `(B)`.
pub fn weighted_cross_entropy(
    logits: &Tensor,
    targets: &Tensor,
    weights: &Tensor,
) -> Result<Tensor> {
    let lsm = candle_nn::ops::log_softmax(logits, D::Minus1)?;
    let nll = (lsm * targets)?.sum(D::Minus1)?.neg()?;
    (nll * weights)?.sum_all()? / weights.sum_all()?.to_scalar::<f32>()?.max(1e-12) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layer_norm_normalises_and_passes_gradients() {
        let mut b = Builder::init(0);
        let ln = Ln::new(&mut b, "ln", 4).unwrap();
        let w = b.param("w", &[2, 4], Init::Uniform(1.0)).unwrap();
        let (vars, _) = b.finish();
        let y = ln.forward(&w).unwrap();
        for row in y.to_vec2::<f32>().unwrap() {
            let m = row.iter().sum::<f32>() / 4.0;
            let v = row.iter().map(|x| (x - m).powi(2)).sum::<f32>() / 4.0;
            assert!(m.abs() < 1e-5 && (v - 1.0).abs() < 1e-3, "{row:?}");
        }
        let loss = y
            .broadcast_mul(&Tensor::new(&[1.0f32, 2.0, 3.0, 4.0], &Device::Cpu).unwrap())
            .unwrap()
            .sum_all()
            .unwrap();
        let g = loss.backward().unwrap();
        for k in ["ln.weight", "ln.bias", "w"] {
            let n = g
                .get(vars[k].as_tensor())
                .expect(k)
                .sqr()
                .unwrap()
                .sum_all()
                .unwrap()
                .to_scalar::<f32>()
                .unwrap();
            assert!(n > 0.0, "{k} gets no gradient");
        }
    }

    #[test]
    fn builder_is_deterministic_per_seed() {
        let mk = |seed| {
            let mut b = Builder::init(seed);
            Lin::new(&mut b, "a", 4, 3, true).unwrap();
            let (vars, _) = b.finish();
            vars["a.weight"]
                .as_tensor()
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap()
        };
        assert_eq!(mk(1), mk(1));
        assert_ne!(mk(1), mk(2));
    }

    #[test]
    fn loading_reports_missing_and_misshapen_tensors() {
        let mut t = HashMap::new();
        t.insert(
            "a.weight".to_string(),
            Tensor::zeros((2, 4), DType::F32, &Device::Cpu).unwrap(),
        );
        t.insert(
            "zzz".to_string(),
            Tensor::zeros(1, DType::F32, &Device::Cpu).unwrap(),
        );
        let mut b = Builder::from_tensors(t);
        Lin::new(&mut b, "a", 4, 3, true).unwrap();
        let (_, errors) = b.finish();
        assert_eq!(errors.len(), 3, "{errors:?}");
        assert!(errors[0].contains("a.weight") && errors[0].contains("shape"));
        assert!(errors[1].contains("a.bias") && errors[1].contains("missing"));
        assert!(errors[2].contains("zzz"));
    }

    #[test]
    fn clipping_bounds_the_global_norm() {
        let mut b = Builder::init(0);
        let w = b.param("w", &[3], Init::Const(1.0)).unwrap();
        let (vars, _) = b.finish();
        let loss = (w * 10.0).unwrap().sum_all().unwrap();
        let mut g = loss.backward().unwrap();
        let before = clip_grad_norm(&mut g, &vars, 1.0).unwrap();
        assert!((before - 10.0 * 3f64.sqrt()).abs() < 1e-4);
        let after = clip_grad_norm(&mut g, &vars, 0.0).unwrap();
        assert!((after - 1.0).abs() < 1e-4, "{after}");
    }

    #[test]
    fn adamw_descends_and_its_state_round_trips() {
        let mut b = Builder::init(0);
        let w = b.param("w", &[2], Init::Const(1.0)).unwrap();
        let (vars, _) = b.finish();
        let mut opt = AdamW::new(vars, 0.1, 0.0).unwrap();
        for _ in 0..20 {
            let loss = w.sqr().unwrap().sum_all().unwrap();
            opt.step(&loss.backward().unwrap()).unwrap();
        }
        let v = w.to_vec1::<f32>().unwrap();
        assert!(v[0].abs() < 0.5, "{v:?}");
        let st = opt.state_tensors("");
        let mut b2 = Builder::init(0);
        b2.param("w", &[2], Init::Const(1.0)).unwrap();
        let (vars2, _) = b2.finish();
        let mut opt2 = AdamW::new(vars2, 0.1, 0.0).unwrap();
        assert!(opt2.load_state("", &st, opt.step_t).is_empty());
        assert_eq!(opt2.step_t, 20);
    }

    #[test]
    fn gaussian_log_prob_matches_the_closed_form() {
        let dev = Device::Cpu;
        let x = Tensor::new(&[[1.0f32, 0.0]], &dev).unwrap();
        let mu = Tensor::new(&[[0.0f32, 0.0]], &dev).unwrap();
        let ls = Tensor::new(&[0.0f32, (2.0f32).ln()], &dev).unwrap();
        let lp = gaussian_log_prob(&x, &mu, &ls)
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()[0];
        let expect =
            -0.5 * (1.0 + 0.0) - 0.5 * 2.0 * (2.0 * std::f32::consts::PI).ln() - (2.0f32).ln();
        assert!((lp - expect).abs() < 1e-5, "{lp} vs {expect}");
    }

    #[test]
    fn weighted_cross_entropy_weights_samples() {
        let dev = Device::Cpu;
        let logits = Tensor::new(&[[0.0f32, 0.0], [10.0, 0.0]], &dev).unwrap();
        let y = Tensor::new(&[[1.0f32, 0.0], [1.0, 0.0]], &dev).unwrap();
        let only_first = Tensor::new(&[1.0f32, 0.0], &dev).unwrap();
        let l = weighted_cross_entropy(&logits, &y, &only_first)
            .unwrap()
            .to_scalar::<f32>()
            .unwrap();
        assert!((l - std::f32::consts::LN_2).abs() < 1e-5);
    }
}
