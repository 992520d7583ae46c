//! Where the fused pass's time goes, by layer group: off unless [`enable`] is called (a
//! relaxed atomic load per section then), for `cargo xtask bench train`. Times are summed
//! over threads (the two halves of a batch run on two), so they are thread-seconds.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// The sections, in the order [`report`] gives them.
pub const SECTIONS: [&str; 10] = [
    "forward/gather rows",
    "forward/embedding (MLP1)",
    "forward/attention (MLP3, softmax)",
    "forward/interaction (MLP2), crowd",
    "forward/joint (MLP4), heads",
    "backward/heads, joint (MLP4)",
    "backward/crowd, softmax",
    "backward/interaction (MLP2)",
    "backward/attention (MLP3)",
    "backward/embedding (MLP1)",
];

static ENABLED: AtomicBool = AtomicBool::new(false);
static NANOS: [AtomicU64; SECTIONS.len()] = [const { AtomicU64::new(0) }; SECTIONS.len()];

/// Starts (or stops) timing, clearing what was timed.
pub fn enable(on: bool) {
    for n in &NANOS {
        n.store(0, Ordering::Relaxed);
    }
    ENABLED.store(on, Ordering::Relaxed);
}

/// Thread-seconds per section since [`enable`].
pub fn report() -> Vec<(&'static str, f64)> {
    SECTIONS
        .iter()
        .zip(&NANOS)
        .map(|(name, n)| (*name, n.load(Ordering::Relaxed) as f64 * 1e-9))
        .collect()
}

/// A stopwatch that charges each lap to a section (nothing when timing is off).
pub(crate) struct Laps(Option<Instant>);

impl Laps {
    pub(crate) fn start() -> Self {
        Self(ENABLED.load(Ordering::Relaxed).then(Instant::now))
    }

    /// Charges the time since the last lap to `section`.
    pub(crate) fn lap(&mut self, section: usize) {
        if let Some(t) = &mut self.0 {
            let now = Instant::now();
            NANOS[section].fetch_add((now - *t).as_nanos() as u64, Ordering::Relaxed);
            *t = now;
        }
    }
}
