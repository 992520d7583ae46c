//! Integration tests of `policy`: the fused network against the same network built from
//! candle ops (values, gradients, finite differences in f64), thread-count independence,
//! model files and their errors.

mod files;
mod gradients;
mod sail;
