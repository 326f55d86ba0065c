//! keyslerp: dense resampling of glTF 2.0 animations by slerp.
//!
//! Reads a glTF asset, evaluates every animation channel at the frames of a
//! chosen rate exactly as the glTF specification says a player must (slerp
//! for linear rotations, the Hermite spline for cubic ones, lerp for the
//! rest), or with linear rotations in Minkowski space ([`Space::Minkowski`]:
//! split-quaternion slerp on the Lorentzian unit sphere, the same great arcs
//! with a different timing), and writes a new asset whose channels carry
//! those frames:
//! float32, unit length, sign-continuous, on one shared time accessor per
//! animation that keeps each clip's exact start and end. Everything else in
//! the file is left as it was.
//!
//! ```no_run
//! use keyslerp::{Asset, ResampleOptions, resample};
//!
//! let asset = Asset::open("walk.gltf")?;
//! let options = ResampleOptions { rate: "30000/1001".parse().unwrap(), ..Default::default() };
//! resample(&asset, &options)?.write("walk-dense.glb".as_ref())?;
//! # Ok::<(), keyslerp::Error>(())
//! ```
//!
//! Layout: [`math`] knows quaternions and nothing else; [`track`] evaluates
//! format-independent keyframe tracks; [`resample`](mod@resample) holds frame
//! rates and the time grid; [`reduce`] chooses the fewest keys within error
//! bounds for slerp and component-lerp players; [`gltf_io`] is the only module that knows glTF.
//! Its [`Model`] reads and checks an asset once: every command
//! ([`resample()`], [`report::report`], [`check::check_asset`]) uses it, so
//! what `resample` refuses, `report` refuses and `check` reports, with the
//! same words.
#![warn(missing_docs, clippy::print_stdout, clippy::print_stderr)]

pub mod analysis;
pub mod batch;
pub mod check;
pub mod code;
pub mod error;
pub mod gltf_io;
pub mod json_path;
pub mod math;
pub mod names;
mod ordered;
pub mod plot;
pub mod reduce;
pub mod report;
pub mod resample;
pub mod track;

pub use error::{Error, ErrorKind, Result};
pub use gltf_io::{
    AnimationSummary, Asset, Model, OutputFormat, Problem, ReadRoots, ResampleOptions, Resampled, resample,
    resample_model, write_resampled,
};
pub use json_path::JsonPath;
pub use math::{Axis, Hemisphere};
pub use ordered::{available_threads, machine_threads};
pub use resample::FrameRate;
pub use track::{AxisChoice, Interpolation, MinkowskiOptions, OnInvalid, Property, RotationReport, Space, Track};
