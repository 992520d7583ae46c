//! Integration tests of `crowd-geom`: property tests over random inputs.

mod properties;
