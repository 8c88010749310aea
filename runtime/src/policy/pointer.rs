//! The plan pointer (Eq. 5) and the pointer classifier g_φ.
//!
//! **What the classifier predicts.** The paper scores slot `k` by the softmax of a
//! classifier over the primitive vocabulary, read at the primitive `u^(k)`. That head does
//! not tell two slots with the same primitive apart and, fed only ψ̄, cannot know which
//! object the active step is about. Here `g_φ` is conditioned on the active step (its
//! primitive, the fixed symbols of its arguments and their tokens) and on the next step's
//! primitive, and emits two logits: `stay` (slot m) and `advance` (slot m+1). Eq. 5 is kept
//! exactly: the admissible set is `K(m) = {m, min(m+1, M)}`, the two logits score its two
//! members, `m_t = argmax` over `K(m_{t-1})` (ties stay), and `b_t = 1[m_t != m_{t-1}]`.
//! Because the head asks "is the active step finished?" about whatever step it is given,
//! it is shared by every primitive and every task.

use super::nn::{Builder, Lin, Ln, Result};
use candle_core::Tensor;

/// The pointer state `m_t` over a plan of `len` steps (0-based).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlanPointer {
    m: usize,
    len: usize,
}

/// One pointer update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PointerStep {
    pub prev: usize,
    pub m: usize,
    /// The boundary flag b_t.
    pub boundary: bool,
}

impl PlanPointer {
    pub fn new(len: usize) -> Self {
        PlanPointer { m: 0, len }
    }
    pub fn get(&self) -> usize {
        self.m
    }
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// `K(m)`: the admissible slots, `{m}` at the last step (or in an empty plan).
    pub fn admissible(&self) -> Vec<usize> {
        if self.m + 1 < self.len {
            vec![self.m, self.m + 1]
        } else {
            vec![self.m]
        }
    }
    /// Whether a classifier decision can change anything.
    pub fn can_advance(&self) -> bool {
        self.m + 1 < self.len
    }
    /// Masked argmax over `K(m)` given `[stay, advance]` scores (logits or probabilities).
    /// Non-finite scores never advance.
    pub fn update(&mut self, scores: [f32; 2]) -> PointerStep {
        let prev = self.m;
        let advance = self.can_advance()
            && scores[1].is_finite()
            && (!scores[0].is_finite() || scores[1] > scores[0]);
        if advance {
            self.m += 1;
        }
        PointerStep {
            prev,
            m: self.m,
            boundary: self.m != prev,
        }
    }
}

/// g_φ: LayerNorm, then a 2-layer GELU MLP, over the classifier row (see `features`).
pub struct Classifier {
    ln: Ln,
    fc1: Lin,
    fc2: Lin,
    out: Lin,
}

impl Classifier {
    pub fn new(b: &mut Builder, input: usize, hidden: usize) -> Result<Self> {
        b.push("classifier");
        let c = Classifier {
            ln: Ln::new(b, "ln", input)?,
            fc1: Lin::new(b, "fc1", input, hidden, true)?,
            fc2: Lin::new(b, "fc2", hidden, hidden, true)?,
            out: Lin::new(b, "out", hidden, 2, true)?,
        };
        b.pop();
        Ok(c)
    }
    /// Logits `(B, 2)`: `[stay, advance]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let h = self.ln.forward(x)?;
        let h = self.fc1.forward(&h)?.gelu()?;
        let h = self.fc2.forward(&h)?.gelu()?;
        self.out.forward(&h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Proposition 1: monotone, at most one slot per decision, inside the plan, and the
        /// segments it induces are ordered and at most M.
        #[test]
        fn prop1_pointer_is_monotone(len in 0usize..8, scores in prop::collection::vec((any::<f32>(), any::<f32>()), 0..200)) {
            let mut p = PlanPointer::new(len);
            let mut trace = vec![p.get()];
            for (s, a) in scores {
                let step = p.update([s, a]);
                prop_assert!(step.m >= step.prev);
                prop_assert!(step.m - step.prev <= 1);
                prop_assert_eq!(step.boundary, step.m != step.prev);
                prop_assert!(step.m < len.max(1));
                trace.push(step.m);
            }
            let segments = 1 + trace.windows(2).filter(|w| w[0] != w[1]).count();
            prop_assert!(segments <= len.max(1));
        }

        /// Proposition 2 at the pointer: with M = 1 the pointer never moves.
        #[test]
        fn prop2_single_step_plan_never_moves(scores in prop::collection::vec((any::<f32>(), any::<f32>()), 0..100)) {
            let mut p = PlanPointer::new(1);
            for (s, a) in scores {
                let step = p.update([s, a]);
                prop_assert_eq!(step.m, 0);
                prop_assert!(!step.boundary);
            }
        }
    }

    #[test]
    fn ties_and_nan_stay() {
        let mut p = PlanPointer::new(3);
        assert_eq!(p.update([1.0, 1.0]).m, 0);
        assert_eq!(p.update([0.0, f32::NAN]).m, 0);
        assert_eq!(p.update([f32::NAN, 1.0]).m, 1);
        assert_eq!(p.admissible(), vec![1, 2]);
        assert_eq!(p.update([0.0, 5.0]).m, 2);
        assert_eq!(p.admissible(), vec![2]);
        assert!(!p.update([0.0, 5.0]).boundary);
    }
}
