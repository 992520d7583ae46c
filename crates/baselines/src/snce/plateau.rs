//! PyTorch's `ReduceLROnPlateau` (mode `min`, relative threshold), as Social-NCE's
//! `imitate.py` uses it on the training loss.

use serde::{Deserialize, Serialize};

/// The scheduler's state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plateau {
    /// The learning rate now.
    pub lr: f64,
    /// Best metric so far.
    pub best: f64,
    /// Epochs since the last improvement.
    pub bad_epochs: u64,
    /// Epochs of cooldown left.
    pub cooldown_left: u64,
}

/// The scheduler's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateauParams {
    /// Multiplier of a reduction.
    pub factor: f64,
    /// Bad epochs tolerated.
    pub patience: u64,
    /// Relative improvement that counts.
    pub threshold: f64,
    /// Epochs after a reduction before counting again.
    pub cooldown: u64,
    /// Lowest learning rate.
    pub min_lr: f64,
}

impl Plateau {
    /// Starts at `lr`.
    pub fn new(lr: f64) -> Self {
        Self {
            lr,
            // Finite, so that it survives JSON (checkpoints): nothing is worse.
            best: f64::MAX,
            bad_epochs: 0,
            cooldown_left: 0,
        }
    }

    /// One epoch's metric.
    pub fn step(&mut self, metric: f64, p: &PlateauParams) {
        if metric < self.best * (1.0 - p.threshold) {
            self.best = metric;
            self.bad_epochs = 0;
        } else {
            self.bad_epochs += 1;
        }
        if self.cooldown_left > 0 {
            self.cooldown_left -= 1;
            self.bad_epochs = 0;
        }
        if self.bad_epochs > p.patience {
            let new = (self.lr * p.factor).max(p.min_lr);
            if self.lr - new > 1e-8 {
                self.lr = new;
            }
            self.cooldown_left = p.cooldown;
            self.bad_epochs = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halves_after_patience_then_cools_down() {
        let p = PlateauParams {
            factor: 0.5,
            patience: 2,
            threshold: 0.01,
            cooldown: 1,
            min_lr: 0.1,
        };
        let mut s = Plateau::new(1.0);
        s.step(1.0, &p); // improvement from ∞
        s.step(0.995, &p); // < 1% better: bad 1
        s.step(0.995, &p); // bad 2
        assert_eq!(s.lr, 1.0);
        s.step(0.995, &p); // bad 3 > patience: halve
        assert_eq!(s.lr, 0.5);
        s.step(0.995, &p); // cooldown
        s.step(0.995, &p);
        s.step(0.995, &p);
        assert_eq!(s.lr, 0.5);
        s.step(0.995, &p);
        assert_eq!(s.lr, 0.25);
        for _ in 0..20 {
            s.step(0.995, &p);
        }
        assert_eq!(s.lr, 0.1, "never below min_lr");
    }
}
