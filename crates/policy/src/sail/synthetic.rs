//! A synthetic SAIL minibatch (random frames with half or all of the pedestrian rows real,
//! targets and Social-NCE samples) for the kernel's tests and `cargo xtask bench snce`.

use rand::{RngExt, SeedableRng};

use crate::sail::fused::{Events, Frames};
use crate::sail::{EventSamples, SailConfig, sail_input};

/// Negatives per pedestrian and time step.
const ZONE: usize = 8;

/// One minibatch as plain rows.
#[derive(Debug, Clone)]
pub struct SyntheticBatch {
    /// `frames × 6`.
    pub robot: Vec<f32>,
    /// `frames × max_humans × 4·max_humans`.
    pub humans: Vec<f32>,
    /// `frames × max_humans`.
    pub mask: Vec<f32>,
    /// `frames × 2` target velocities.
    pub target: Vec<f32>,
    /// The contrastive frames, increasing.
    pub rows: Vec<u32>,
    /// Their samples: `horizon` positives and `horizon × max_humans × 8` negatives each
    /// (the negatives of padded pedestrians masked out).
    pub samples: EventSamples,
}

impl SyntheticBatch {
    /// `frames` frames drawn from `seed`: frame k has all `cfg.max_humans` pedestrians when
    /// k is odd and half of them otherwise; the frames for which `contrastive(k)` holds get
    /// event samples over `horizon` steps, times centred on zero.
    pub fn new(
        cfg: &SailConfig,
        frames: usize,
        horizon: usize,
        contrastive: impl Fn(u32) -> bool,
        seed: u64,
    ) -> Self {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut u = |s: f32| (rng.random::<f32>() - 0.5) * 2.0 * s;
        let (b, n, w) = (frames, cfg.max_humans, cfg.human_features());
        let (mut robot, mut humans, mut mask) =
            (vec![0f32; b * 6], vec![0f32; b * n * w], vec![0f32; b * n]);
        let (mut target, mut reals) = (Vec::new(), Vec::new());
        for k in 0..b {
            let real = if k % 2 == 1 { n } else { n / 2 };
            reals.push(real);
            let r = [u(4.0), u(4.0), u(1.0), u(1.0), u(4.0), u(4.0)];
            let hs: Vec<[f32; 4]> = (0..real)
                .map(|_| [u(4.0), u(4.0), u(1.0), u(1.0)])
                .collect();
            sail_input(
                cfg,
                r,
                &hs,
                &mut robot[6 * k..6 * k + 6],
                &mut humans[k * n * w..(k + 1) * n * w],
                &mut mask[k * n..(k + 1) * n],
            );
            target.extend_from_slice(&[u(1.0), u(1.0)]);
        }
        let rows: Vec<u32> = (0..b as u32).filter(|&k| contrastive(k)).collect();
        let mid = (horizon as f32 - 1.0) / 2.0;
        let mut samples = EventSamples {
            frames: rows.len(),
            horizon,
            negatives: horizon * n * ZONE,
            pos: Vec::new(),
            pos_time: (0..horizon).map(|t| t as f32 - mid).collect(),
            neg: Vec::new(),
            neg_time: (0..horizon)
                .flat_map(|t| std::iter::repeat_n(t as f32 - mid, n * ZONE))
                .collect(),
            neg_mask: Vec::new(),
        };
        for &r in &rows {
            for _ in 0..horizon {
                samples.pos.extend_from_slice(&[u(2.0), u(2.0)]);
            }
            for _ in 0..horizon {
                for j in 0..n {
                    for _ in 0..ZONE {
                        samples.neg.extend_from_slice(&[u(3.0), u(3.0)]);
                        samples.neg_mask.push((j < reals[r as usize]) as u8 as f32);
                    }
                }
            }
        }
        Self {
            robot,
            humans,
            mask,
            target,
            rows,
            samples,
        }
    }

    /// The frames, as the kernel takes them.
    pub fn frames(&self) -> Frames<'_> {
        Frames {
            frames: self.target.len() / 2,
            robot: &self.robot,
            humans: &self.humans,
            mask: &self.mask,
        }
    }

    /// The contrastive part at temperature `tau` and weight `weight`.
    pub fn events(&self, tau: f32, weight: f32) -> Events<'_> {
        Events {
            rows: &self.rows,
            samples: &self.samples,
            tau,
            weight,
        }
    }
}
