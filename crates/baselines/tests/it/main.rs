//! Integration tests of the baseline trainers.

mod sarl;
mod snce;
