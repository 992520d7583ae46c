//! Integration tests of `socialforce`: golden comparisons with PySocialForce 1.1.2, property
//! tests over random scenes, and the errors of bad input.

mod bad_input;
mod golden;
mod no_alloc;
mod properties;
mod threads;
mod walls;
