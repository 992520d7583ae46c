//! Integration tests of `crowdnav`: hand-built scenes for each reward term and collision
//! along the step, the group sampler's statistics, property tests, and the paper's world
//! against PySocialForce recordings.

mod golden;
mod lookahead;
mod properties;
mod scenes;
mod sensing;
mod walls;
