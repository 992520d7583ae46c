//! The shipped configs and Table I's models, embedded in the extension so that an installed
//! package reaches them from any directory (`groupnav.shipped` writes them once into a
//! cache folder with the checkout's layout, so the paths inside the configs resolve).
//! A test holds every embedded file to the checkout's bytes.

use pyo3::prelude::*;
use pyo3::types::PyBytes;

/// Every shipped file: its path in the checkout and its bytes.
const FILES: &[(&str, &[u8])] = &[
    (
        "configs/crowdnav.toml",
        include_bytes!("../../../configs/crowdnav.toml"),
    ),
    (
        "configs/paper.toml",
        include_bytes!("../../../configs/paper.toml"),
    ),
    (
        "configs/socialforce.toml",
        include_bytes!("../../../configs/socialforce.toml"),
    ),
    (
        "configs/sweeps/paper_seeds.toml",
        include_bytes!("../../../configs/sweeps/paper_seeds.toml"),
    ),
    (
        "configs/train/group_aware.toml",
        include_bytes!("../../../configs/train/group_aware.toml"),
    ),
    (
        "configs/train/group_aware_10.toml",
        include_bytes!("../../../configs/train/group_aware_10.toml"),
    ),
    (
        "configs/train/group_aware_10_disc.toml",
        include_bytes!("../../../configs/train/group_aware_10_disc.toml"),
    ),
    (
        "configs/train/group_aware_single10.toml",
        include_bytes!("../../../configs/train/group_aware_single10.toml"),
    ),
    (
        "configs/train/group_unaware.toml",
        include_bytes!("../../../configs/train/group_unaware.toml"),
    ),
    (
        "configs/train/groupnav.toml",
        include_bytes!("../../../configs/train/groupnav.toml"),
    ),
    (
        "configs/train/sarl.toml",
        include_bytes!("../../../configs/train/sarl.toml"),
    ),
    (
        "configs/train/socialnce.toml",
        include_bytes!("../../../configs/train/socialnce.toml"),
    ),
    (
        "configs/train/socialnce_nocl.toml",
        include_bytes!("../../../configs/train/socialnce_nocl.toml"),
    ),
    (
        "models/group_aware.safetensors",
        include_bytes!("../../../models/group_aware.safetensors"),
    ),
    (
        "models/sarl.safetensors",
        include_bytes!("../../../models/sarl.safetensors"),
    ),
    (
        "models/socialnce_nocl.safetensors",
        include_bytes!("../../../models/socialnce_nocl.safetensors"),
    ),
    (
        "models/socialnce.safetensors",
        include_bytes!("../../../models/socialnce.safetensors"),
    ),
    (
        "models/groupnav.safetensors",
        include_bytes!("../../../models/groupnav.safetensors"),
    ),
    (
        "models/group_unaware.safetensors",
        include_bytes!("../../../models/group_unaware.safetensors"),
    ),
];

/// The shipped files as `(path, bytes)`, in the checkout's layout.
#[pyfunction]
pub(crate) fn shipped_files(py: Python<'_>) -> Vec<(&'static str, Bound<'_, PyBytes>)> {
    FILES
        .iter()
        .map(|(path, bytes)| (*path, PyBytes::new(py, bytes)))
        .collect()
}
