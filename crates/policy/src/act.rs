//! Choosing actions from logits: the argmax (evaluation, the paper's choice) or a draw
//! from the categorical distribution (training), with our own seeded RNG.

use rand::RngExt;

/// Index of the largest logit (the first of equals).
pub fn argmax(logits: &[f32]) -> usize {
    let mut best = 0;
    for (i, x) in logits.iter().enumerate() {
        if *x > logits[best] {
            best = i;
        }
    }
    best
}

/// Log-probabilities of the categorical distribution with these logits.
pub fn log_softmax(logits: &[f32], out: &mut Vec<f32>) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f32 = logits.iter().map(|x| (x - max).exp()).sum();
    let log_sum = sum.ln() + max;
    out.clear();
    out.extend(logits.iter().map(|x| x - log_sum));
}

/// A draw from the categorical distribution with these logits, and its log-probability.
pub fn sample(logits: &[f32], rng: &mut impl rand::Rng) -> (usize, f32) {
    let mut logp = Vec::with_capacity(logits.len());
    log_softmax(logits, &mut logp);
    let u: f64 = rng.random();
    let mut acc = 0.0f64;
    for (i, lp) in logp.iter().enumerate() {
        acc += (*lp as f64).exp();
        if u < acc {
            return (i, *lp);
        }
    }
    // Rounding left the sum just below 1: the last action with any mass.
    let last = logp
        .iter()
        .rposition(|lp| lp.is_finite())
        .unwrap_or(logp.len() - 1);
    (last, logp[last])
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn argmax_and_sampling_follow_the_logits() {
        assert_eq!(argmax(&[0.1, 2.0, 2.0, -1.0]), 1);
        let logits = [0.0f32, (3.0f32).ln(), f32::NEG_INFINITY];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut counts = [0usize; 3];
        for _ in 0..20_000 {
            let (a, lp) = sample(&logits, &mut rng);
            counts[a] += 1;
            assert!((lp - [0.25f32.ln(), 0.75f32.ln(), 0.0][a]).abs() < 1e-5 || a == 2);
        }
        assert_eq!(counts[2], 0);
        let share = counts[1] as f64 / 20_000.0;
        assert!((share - 0.75).abs() < 0.015, "{share}");
    }
}
