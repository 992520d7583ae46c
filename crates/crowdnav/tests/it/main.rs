//! Integration tests of `crowdnav`: hand-built scenes for each reward term and collision
//! along the step, the group sampler's statistics, and property tests.

mod properties;
mod scenes;
