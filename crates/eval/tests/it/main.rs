//! Integration tests of `eval`: each metric on hand-built trajectories with known answers,
//! the table writers, and a small end-to-end evaluation.

mod end_to_end;
mod field_metrics;
mod fits;
mod hand_built;
mod wall_attention;
