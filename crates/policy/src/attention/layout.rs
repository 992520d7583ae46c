//! Where each weight and bias lives in the one flat parameter vector, in name order, and
//! how they are initialised from a seeded RNG (candle's CPU RNG cannot be seeded).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::NetConfig;
use crate::layers::{Linear, ParamSpec, lay_out, linear_of};

/// The whole network's layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// Every tensor, sorted by name; offsets increase in this order.
    pub params: Vec<ParamSpec>,
    pub(crate) embedding: Vec<Linear>,
    pub(crate) interaction: Vec<Linear>,
    /// MLP3, its final layer to one score included; the first layer's input is [e, mean e].
    pub(crate) attention: Vec<Linear>,
    pub(crate) joint: Vec<Linear>,
    pub(crate) policy: Linear,
    pub(crate) value: Linear,
    /// The wall rows' embedding MLP (empty for the paper's network).
    pub(crate) walls: Vec<Linear>,
    /// Total number of parameters.
    pub size: usize,
}

/// The layer chain of one MLP: `(group name, [(input, output)])`.
fn chain(input: usize, widths: &[usize]) -> Vec<(usize, usize)> {
    let mut dims = Vec::with_capacity(widths.len());
    let mut i = input;
    for &o in widths {
        dims.push((i, o));
        i = o;
    }
    dims
}

impl Layout {
    /// The layout of `cfg` (assumed valid).
    pub fn new(cfg: &NetConfig) -> Self {
        let embed = cfg.embed();
        let mut attention_widths = cfg.mlp3.clone();
        attention_widths.push(1);
        let mut groups: Vec<(&str, Vec<(usize, usize)>)> = vec![
            ("attention", chain(2 * embed, &attention_widths)),
            ("embedding", chain(cfg.row_features, &cfg.mlp1)),
            ("interaction", chain(embed, &cfg.mlp2)),
            (
                "joint",
                chain(cfg.self_features + cfg.interaction(), &cfg.mlp4),
            ),
            ("policy", vec![(cfg.joint(), cfg.n_actions)]),
            ("value", vec![(cfg.joint(), 1)]),
        ];
        if cfg.sees_walls() {
            groups.push(("walls", chain(cfg.row_features, &cfg.mlp_walls)));
        }
        // Names first, then sorted, then offsets: the flat vector is in name order.
        let mut named: Vec<(String, Vec<usize>)> = Vec::new();
        for (group, dims) in &groups {
            for (k, &(i, o)) in dims.iter().enumerate() {
                let prefix = if dims.len() == 1 && (*group == "policy" || *group == "value") {
                    group.to_string()
                } else {
                    format!("{group}.{k}")
                };
                named.push((format!("{prefix}.weight"), vec![o, i]));
                named.push((format!("{prefix}.bias"), vec![o]));
            }
        }
        let (params, size) = lay_out(named);
        let linear = |name: &str| linear_of(&params, name);
        let mlp = |group: &str, n: usize| (0..n).map(|k| linear(&format!("{group}.{k}"))).collect();
        Self {
            embedding: mlp("embedding", cfg.mlp1.len()),
            interaction: mlp("interaction", cfg.mlp2.len()),
            attention: mlp("attention", attention_widths.len()),
            joint: mlp("joint", cfg.mlp4.len()),
            policy: linear("policy"),
            value: linear("value"),
            walls: mlp(
                "walls",
                if cfg.sees_walls() {
                    cfg.mlp_walls.len()
                } else {
                    0
                },
            ),
            size,
            params,
        }
    }

    /// Multiply-add FLOPs of one forward pass for one sample with `rows` real pedestrians,
    /// as the fused pass computes it: the per-row layers for every row, the mean
    /// embedding's half of the attention's first layer, MLP4 and the heads once per sample.
    /// (A wall row costs the same, with the walls' embedding in place of MLP1's.)
    pub fn forward_flops(&self, rows: f64) -> f64 {
        let flops = |l: &Linear| 2.0 * (l.input * l.output) as f64;
        let first = self.attention[0];
        let half = 2.0 * (first.input / 2 * first.output) as f64;
        let per_row = self.embedding.iter().map(flops).sum::<f64>()
            + self.interaction.iter().map(flops).sum::<f64>()
            + half
            + self.attention[1..].iter().map(flops).sum::<f64>();
        let per_sample = half
            + self.joint.iter().map(flops).sum::<f64>()
            + flops(&self.policy)
            + flops(&self.value);
        per_row * rows + per_sample
    }

    /// Initial parameters from `seed`: orthogonal weights (gain √2 in hidden layers, 1 for
    /// the attention score and the value, 0.01 for the policy logits, so that the first
    /// policy is nearly uniform), zero biases; the CleanRL/Atari PPO initialisation.
    pub fn init(&self, seed: u64) -> Vec<f32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut flat = vec![0f32; self.size];
        let last_attention = self.attention.len() - 1;
        let layers = self
            .attention
            .iter()
            .enumerate()
            .map(|(k, l)| {
                (
                    *l,
                    if k == last_attention {
                        1.0
                    } else {
                        2f64.sqrt()
                    },
                )
            })
            .chain(self.embedding.iter().map(|l| (*l, 2f64.sqrt())))
            .chain(self.interaction.iter().map(|l| (*l, 2f64.sqrt())))
            .chain(self.joint.iter().map(|l| (*l, 2f64.sqrt())))
            .chain([(self.policy, 0.01), (self.value, 1.0)])
            // Drawn last, so that a wall-aware network's shared layers start as the paper's.
            .chain(self.walls.iter().map(|l| (*l, 2f64.sqrt())));
        for (layer, gain) in layers {
            let w = orthogonal(layer.output, layer.input, gain, &mut rng);
            flat[layer.w..layer.w + w.len()].copy_from_slice(&w);
        }
        flat
    }
}

/// A `rows × cols` matrix with orthonormal rows (or columns, if there are more rows than
/// columns) times `gain`: Gram–Schmidt on Gaussian draws, in f64.
fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut ChaCha8Rng) -> Vec<f32> {
    let (n, m) = if rows <= cols {
        (rows, cols)
    } else {
        (cols, rows)
    };
    // n orthonormal vectors of length m.
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(n);
    while basis.len() < n {
        let mut v: Vec<f64> = (0..m).map(|_| StandardNormal.sample(rng)).collect();
        for _ in 0..2 {
            for b in &basis {
                let dot: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
                v.iter_mut().zip(b).for_each(|(x, y)| *x -= dot * y);
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 1e-6 {
            v.iter_mut().for_each(|x| *x /= norm);
            basis.push(v);
        }
    }
    let mut out = vec![0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let x = if rows <= cols {
                basis[r][c]
            } else {
                basis[c][r]
            };
            out[r * cols + c] = (gain * x) as f32;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_network_has_sarl_size_and_name_order() {
        let layout = Layout::new(&NetConfig::default());
        // SARL's trunk with an 81-way policy head and a value head.
        assert_eq!(layout.size, 104_683);
        let names: Vec<&str> = layout.params.iter().map(|p| p.name.as_str()).collect();
        let mut sorted = names.clone();
        sorted.sort();
        assert_eq!(names, sorted);
        assert_eq!(names[0], "attention.0.bias");
        assert!(names.contains(&"policy.weight") && names.contains(&"value.bias"));
        assert_eq!(layout.attention[0].input, 200);
        assert_eq!(layout.joint[0].input, 56);
    }

    #[test]
    fn forward_flops_count_every_multiply_add_once() {
        // Table II by hand: per row 13·150 + 150·100 (MLP1), 100·100 + 100·50 (MLP2),
        // 100·100 (e's half of MLP3's first layer), 100·100 + 100·1 (the rest of MLP3);
        // per sample 100·100 (the mean's half), 56·150 + 150·100 + 100·100 (MLP4), 100·82.
        let per_row = 13 * 150 + 150 * 100 + 100 * 100 + 100 * 50 + 100 * 100 + 100 * 100 + 100;
        let per_sample = 100 * 100 + 56 * 150 + 150 * 100 + 100 * 100 + 100 * 82;
        let layout = Layout::new(&NetConfig::default());
        let want = 2.0 * (3 * per_row + per_sample) as f64;
        assert_eq!(layout.forward_flops(3.0), want);
    }

    #[test]
    fn init_is_seeded_and_orthogonal() {
        let layout = Layout::new(&NetConfig::default());
        let (a, b, c) = (layout.init(1), layout.init(1), layout.init(2));
        assert_eq!(a, b);
        assert_ne!(a, c);
        // embedding.1: 100 × 150, orthonormal rows times √2.
        let l = layout.embedding[1];
        let w = &a[l.w..l.w + l.input * l.output];
        for i in 0..l.output {
            for j in 0..l.output {
                let dot: f64 = (0..l.input)
                    .map(|k| w[i * l.input + k] as f64 * w[j * l.input + k] as f64)
                    .sum();
                let want = if i == j { 2.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-5, "{i} {j} {dot}");
            }
        }
        assert!(
            a[layout.policy.b..layout.policy.b + 81]
                .iter()
                .all(|x| *x == 0.0)
        );
    }
}
