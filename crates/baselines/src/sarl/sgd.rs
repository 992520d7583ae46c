//! SGD with momentum, PyTorch's formulation (no dampening, no Nesterov), on a flat
//! parameter vector: `b ← μ·b + g; p ← p − lr·b`.

/// The momentum buffer.
#[derive(Debug, Clone, PartialEq)]
pub struct Sgd {
    /// The buffer `b` (zero before the first step, which makes the first step `b = g`).
    pub buf: Vec<f32>,
    /// μ.
    pub momentum: f32,
}

impl Sgd {
    /// A fresh optimiser for `n` parameters.
    pub fn new(n: usize, momentum: f64) -> Self {
        Self {
            buf: vec![0.0; n],
            momentum: momentum as f32,
        }
    }

    /// One step with learning rate `lr`.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32], lr: f64) {
        assert_eq!(params.len(), grads.len());
        let lr = lr as f32;
        for ((p, g), b) in params.iter_mut().zip(grads).zip(&mut self.buf) {
            *b = self.momentum * *b + g;
            *p -= lr * *b;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_steps_by_hand() {
        let mut sgd = Sgd::new(1, 0.9);
        let mut p = [1.0f32];
        sgd.step(&mut p, &[2.0], 0.1); // b = 2, p = 1 - 0.2
        assert!((p[0] - 0.8).abs() < 1e-7);
        sgd.step(&mut p, &[1.0], 0.1); // b = 0.9·2 + 1 = 2.8, p = 0.8 - 0.28
        assert!((p[0] - 0.52).abs() < 1e-6);
    }
}
