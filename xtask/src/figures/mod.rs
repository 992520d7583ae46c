//! The figures xtask draws: scenes and trials (`plot`, `render`: `cargo xtask render`,
//! Fig. 4 of `cargo xtask table1`). Training curves are `groupnav_viz::curve`'s.

pub(crate) mod plot;
pub(crate) mod render;
