//! groupnav's trials as MCAP files that Foxglove opens: one file per trial, its steps as
//! `foxglove.SceneUpdate` messages (people coloured by group with their attention weights,
//! the robot, its goal, the groups' hulls, the walls) on `/scene`, the robot as a
//! `foxglove.PoseInFrame` on `/robot`, and each step's distances, reward terms and outcome
//! as `groupnav.Step` on `/step` (for Foxglove's plots). Messages are JSON with JSON
//! schemas (MCAP's `json` / `jsonschema` encodings), stamped with the trial's simulated time.
//!
//! `docs/deploy.md` ("Recordings") shows how to open one.

mod scene;
mod schemas;
mod writer;

pub use writer::{Error, file_name, write_trial, write_trials};
