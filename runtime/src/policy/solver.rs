//! The solver π_l: the primitive-conditioned bridge (Eq. 6) and a chunked action head
//! (Eq. 7) emitting `H` actions per decision, as a diagonal Gaussian with a learnable
//! log-std so that an RL stage can sample it.
//!
//! The [`Solver`] trait is the backbone boundary: it takes the normalised solver rows of
//! `features` (whose column groups are given by a [`SolverLayout`]) and returns the chunk
//! distribution in normalised action space. [`MlpChunkSolver`] is the default backbone:
//!
//! ```text
//! e_t = W_u [onehot(u); arg symbols] + W_ψ [c_t; ψ̄_t] + W_S S_t (+ W_m ptr)   ∈ R^{d_e}
//! h   = e_t + Σ_blocks  W2 GELU(W1 LN(h))                                     (residual MLP)
//! μ   = W_o LN(h) ∈ R^{H·7},   log σ ∈ R^{H·7} (a free parameter)
//! g   = W_g LN(h) ∈ R^H          (with a gripper head: logits of "close the gripper")
//! ```
//!
//! The gripper head (`arch.gripper_head`) makes closing the gripper a binary decision,
//! trained with a binary cross-entropy on the expert's commands (it closes with +1 only),
//! so that a grasp is never executed with a half-closed finger target; the regressed
//! gripper value then only gives the opening ([`super::Policy::chunk_of_row`]).
//!
//! An MLP rather than the paper's 4-layer causal transformer: with 1-40 demonstrations and a
//! 2-core CPU budget, a ~0.7M-parameter MLP trains in minutes and decides in tens of µs;
//! the chunk is still emitted in one forward call.

use super::features::SolverLayout;
use super::nn::{Builder, Init, Lin, Ln, Result};
use crate::obs::ACTION_DIM;
use candle_core::Tensor;

/// A chunk distribution in normalised action space.
pub struct ChunkDist {
    /// `(B, H·7)`, time-major (`[a_t; a_{t+1}; ...]`).
    pub mean: Tensor,
    /// `(H·7)`.
    pub log_std: Tensor,
    /// `(B, H)` logits of closing the gripper, with a gripper head.
    pub close_logits: Option<Tensor>,
}

/// A chunked low-level policy over the solver rows.
pub trait Solver: Send + Sync {
    fn horizon(&self) -> usize;
    fn layout(&self) -> SolverLayout;
    /// `x`: `(B, layout.width())` normalised rows.
    fn forward(&self, x: &Tensor) -> Result<ChunkDist>;
}

struct Block {
    ln: Ln,
    fc1: Lin,
    fc2: Lin,
}

pub struct MlpChunkSolver {
    layout: SolverLayout,
    horizon: usize,
    w_u: Option<Lin>,
    w_psi: Lin,
    w_s: Lin,
    w_m: Option<Lin>,
    blocks: Vec<Block>,
    ln_out: Ln,
    head: Lin,
    log_std: Tensor,
    grip: Option<Lin>,
}

impl MlpChunkSolver {
    pub fn new(
        b: &mut Builder,
        layout: SolverLayout,
        horizon: usize,
        d_embed: usize,
        hidden: usize,
        blocks: usize,
        gripper_head: bool,
    ) -> Result<Self> {
        b.push("solver");
        let width = |r: (usize, usize)| r.1 - r.0;
        let w_u = if width(layout.sym) > 0 {
            Some(Lin::new(b, "w_u", width(layout.sym), d_embed, false)?)
        } else {
            None
        };
        let w_psi = Lin::new(b, "w_psi", width(layout.ctx), d_embed, true)?;
        let w_s = Lin::new(b, "w_s", width(layout.proprio), d_embed, false)?;
        let w_m = if width(layout.ptr) > 0 {
            Some(Lin::new(b, "w_m", width(layout.ptr), d_embed, false)?)
        } else {
            None
        };
        let mut bs = Vec::new();
        for i in 0..blocks {
            b.push(&format!("block{i}"));
            bs.push(Block {
                ln: Ln::new(b, "ln", d_embed)?,
                fc1: Lin::new(b, "fc1", d_embed, hidden, true)?,
                fc2: Lin::new(b, "fc2", hidden, d_embed, true)?,
            });
            b.pop();
        }
        let ln_out = Ln::new(b, "ln_out", d_embed)?;
        let head = Lin::new(b, "head", d_embed, horizon * ACTION_DIM, true)?;
        let log_std = b.param("log_std", &[horizon * ACTION_DIM], Init::Const(0.0))?;
        let grip = if gripper_head {
            Some(Lin::new(b, "grip", d_embed, horizon, true)?)
        } else {
            None
        };
        b.pop();
        Ok(MlpChunkSolver {
            layout,
            horizon,
            w_u,
            w_psi,
            w_s,
            w_m,
            blocks: bs,
            ln_out,
            head,
            log_std,
            grip,
        })
    }

    /// The bridge e_t.
    pub fn bridge(&self, x: &Tensor) -> Result<Tensor> {
        let cols = |r: (usize, usize)| x.narrow(1, r.0, r.1 - r.0);
        let mut e = (self.w_psi.forward(&cols(self.layout.ctx)?)?
            + self.w_s.forward(&cols(self.layout.proprio)?)?)?;
        if let Some(w) = &self.w_u {
            e = (e + w.forward(&cols(self.layout.sym)?)?)?;
        }
        if let Some(w) = &self.w_m {
            e = (e + w.forward(&cols(self.layout.ptr)?)?)?;
        }
        Ok(e)
    }
}

impl Solver for MlpChunkSolver {
    fn horizon(&self) -> usize {
        self.horizon
    }
    fn layout(&self) -> SolverLayout {
        self.layout
    }
    fn forward(&self, x: &Tensor) -> Result<ChunkDist> {
        let mut h = self.bridge(x)?;
        for blk in &self.blocks {
            let y = blk
                .fc2
                .forward(&blk.fc1.forward(&blk.ln.forward(&h)?)?.gelu()?)?;
            h = (h + y)?;
        }
        let z = self.ln_out.forward(&h)?;
        let mean = self.head.forward(&z)?;
        let close_logits = self.grip.as_ref().map(|g| g.forward(&z)).transpose()?;
        Ok(ChunkDist {
            mean,
            log_std: self.log_std.clone(),
            close_logits,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{DType, Device};

    fn layout() -> SolverLayout {
        SolverLayout {
            sym: (0, 3),
            ctx: (3, 8),
            proprio: (8, 10),
            ptr: (10, 10),
        }
    }

    #[test]
    fn emits_one_chunk_per_row() {
        let mut b = Builder::init(3);
        let s = MlpChunkSolver::new(&mut b, layout(), 8, 16, 32, 2, true).unwrap();
        let x = Tensor::ones((5, 10), DType::F32, &Device::Cpu).unwrap();
        let d = s.forward(&x).unwrap();
        assert_eq!(d.mean.dims(), &[5, 8 * ACTION_DIM]);
        assert_eq!(d.log_std.dims(), &[8 * ACTION_DIM]);
        assert_eq!(d.close_logits.unwrap().dims(), &[5, 8]);
    }

    #[test]
    fn the_symbolic_stream_reaches_the_output() {
        let mut b = Builder::init(3);
        let s = MlpChunkSolver::new(&mut b, layout(), 2, 16, 32, 1, false).unwrap();
        let x0 = Tensor::zeros((1, 10), DType::F32, &Device::Cpu).unwrap();
        let mut v = vec![0f32; 10];
        v[1] = 1.0; // another primitive, same context and state
        let x1 = Tensor::from_vec(v, (1, 10), &Device::Cpu).unwrap();
        let e0 = s.bridge(&x0).unwrap().to_vec2::<f32>().unwrap();
        let e1 = s.bridge(&x1).unwrap().to_vec2::<f32>().unwrap();
        assert_ne!(e0, e1);
    }
}
