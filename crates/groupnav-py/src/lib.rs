//! `groupnav._groupnav`: the Rust core of the `groupnav` Python package (see
//! `docs/python.md`). Thin classes over the workspace crates: [`env::EnvCore`] (one
//! environment), [`vec_env::VecCore`] (many, stepped in Rust threads with the GIL
//! released), [`sf::SimCore`] (the social force simulator behind
//! `groupnav.socialforce.Simulator`), [`policy::PolicyCore`] (a shipped model), [`evaluate`] (`cargo xtask eval`'s evaluation)
//! and [`train`] (`cargo xtask train`'s driver).
//! The Python layer (`python/groupnav/`) gives them Gymnasium's and PySocialForce's APIs.
//!
//! Every Rust error becomes a Python exception; a Rust panic becomes pyo3's
//! `PanicException` and never aborts the interpreter.

use pyo3::prelude::*;

mod convert;
mod deploy;
mod env;
mod evaluate;
mod policy;
mod sf;
mod shipped;
mod train;
mod vec_env;
mod world;

#[pymodule]
fn _groupnav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("JOINT_STATE_LEN", crowdnav::JOINT_STATE_LEN)?;
    m.add("ROBOT_STATE_LEN", crowdnav::ROBOT_STATE_LEN)?;
    m.add("HUMAN_STATE_LEN", crowdnav::HUMAN_STATE_LEN)?;
    m.add_class::<env::EnvCore>()?;
    m.add_class::<vec_env::VecCore>()?;
    m.add_class::<sf::SimCore>()?;
    m.add_class::<policy::PolicyCore>()?;
    m.add_class::<deploy::ControllerCore>()?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate_named, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate_scenarios_named, m)?)?;
    m.add_function(wrap_pyfunction!(world::scenario_names, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::metric_keys, m)?)?;
    m.add_class::<evaluate::TrialBatch>()?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add_function(wrap_pyfunction!(shipped::shipped_files, m)?)?;
    m.add_function(wrap_pyfunction!(train::check_config, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::table_columns, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::t_half_width, m)?)?;
    Ok(())
}
