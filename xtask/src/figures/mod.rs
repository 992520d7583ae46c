//! The figures xtask draws: training curves from a run's log (`curve`), scenes and trials
//! (`plot`, `render`: `cargo xtask render`, Fig. 4 of `cargo xtask table1`).

pub(crate) mod curve;
pub(crate) mod plot;
pub(crate) mod render;
