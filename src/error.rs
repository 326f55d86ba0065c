//! The crate's error type: what went wrong, in which file, where in its JSON.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::json_path::JsonPath;

/// An error reading, resampling or writing an asset.
///
/// Displays as one line: `FILE: JSON.PATH: message`, for example
/// `walk.gltf: animations[0].samplers[2].output: accessors[7] has 5 elements, expected 3`.
#[derive(Debug)]
pub struct Error {
    /// The file concerned, when known.
    pub file: Option<PathBuf>,
    /// The JSON path inside the asset, when the problem is inside it.
    pub pointer: Option<JsonPath>,
    /// What went wrong.
    pub kind: ErrorKind,
}

/// The kinds of [`Error`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ErrorKind {
    /// Reading or writing a file failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The bytes are neither glTF JSON nor a binary glTF container.
    #[error("not a glTF file: {0}")]
    NotGltf(String),
    /// The binary container is damaged.
    #[error("invalid GLB container: {0}")]
    Glb(String),
    /// JSON syntax error.
    #[error("invalid JSON: {0}")]
    Json(String),
    /// The JSON is well-formed but breaks a glTF rule the tool relies on.
    #[error("{0}")]
    Invalid(String),
    /// A sampler's keys cannot be evaluated.
    #[error(transparent)]
    Track(Box<crate::track::TrackError>),
    /// A channel's keys cannot be interpolated; `context` names the
    /// animation, sampler and node.
    #[error("{context}: {source}")]
    Channel {
        /// Animation, sampler and node of the channel.
        context: String,
        /// What is wrong with its keys.
        source: Box<crate::track::TrackError>,
    },
    /// The asset uses something this tool does not handle.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// The output would pass a size limit at the chosen frame rate.
    #[error("{0}")]
    OutputTooLarge(String),
    /// The requested operation or output is not possible.
    #[error("{0}")]
    Usage(String),
    /// No keys on the allowed times hold a reduction's error bound.
    #[error("{0}")]
    Reduction(String),
    /// The asset names a file outside the folders that may be read.
    #[error("{0}")]
    Forbidden(String),
}

impl Error {
    /// An error of `kind` with no file or path yet.
    pub fn new(kind: impl Into<ErrorKind>) -> Error {
        Error {
            file: None,
            pointer: None,
            kind: kind.into(),
        }
    }

    /// An [`ErrorKind::Invalid`] at JSON path `pointer`.
    pub fn invalid(pointer: impl Into<JsonPath>, message: impl Into<String>) -> Error {
        Error::new(ErrorKind::Invalid(message.into())).at(pointer)
    }

    /// An error that only a bug in keyslerp can cause (an output laid out
    /// one way and filled another), reported as a failure to write rather
    /// than a panic.
    pub(crate) fn internal(message: impl std::fmt::Display) -> Error {
        Error::new(ErrorKind::Io(std::io::Error::other(format!(
            "internal error: {message}"
        ))))
    }

    /// Sets the JSON path if none is set yet.
    pub fn at(mut self, pointer: impl Into<JsonPath>) -> Error {
        if self.pointer.is_none() {
            self.pointer = Some(pointer.into());
        }
        self
    }

    /// Sets the file if none is set yet.
    pub fn in_file(mut self, file: impl AsRef<Path>) -> Error {
        if self.file.is_none() {
            self.file = Some(file.as_ref().to_path_buf());
        }
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}: ", file.display())?;
        }
        if let Some(pointer) = self.pointer.as_ref().filter(|p| !p.is_root()) {
            write!(f, "{pointer}: ")?;
        }
        f.write_str(&self.message())
    }
}

impl Error {
    /// What went wrong, on one line, without the file and the JSON path.
    pub fn message(&self) -> String {
        // Keep the message on one line whatever the source said.
        let msg = self.kind.to_string();
        msg.lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join(" ")
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.kind.source()
    }
}

/// Copies every kind; an I/O error is copied as its kind and message.
impl Clone for Error {
    fn clone(&self) -> Error {
        let kind = match &self.kind {
            ErrorKind::Io(e) => ErrorKind::Io(std::io::Error::new(e.kind(), e.to_string())),
            ErrorKind::NotGltf(s) => ErrorKind::NotGltf(s.clone()),
            ErrorKind::Glb(s) => ErrorKind::Glb(s.clone()),
            ErrorKind::Json(s) => ErrorKind::Json(s.clone()),
            ErrorKind::Invalid(s) => ErrorKind::Invalid(s.clone()),
            ErrorKind::Track(e) => ErrorKind::Track(e.clone()),
            ErrorKind::Channel { context, source } => ErrorKind::Channel {
                context: context.clone(),
                source: source.clone(),
            },
            ErrorKind::Unsupported(s) => ErrorKind::Unsupported(s.clone()),
            ErrorKind::OutputTooLarge(s) => ErrorKind::OutputTooLarge(s.clone()),
            ErrorKind::Forbidden(s) => ErrorKind::Forbidden(s.clone()),
            ErrorKind::Reduction(s) => ErrorKind::Reduction(s.clone()),
            ErrorKind::Usage(s) => ErrorKind::Usage(s.clone()),
        };
        Error {
            file: self.file.clone(),
            pointer: self.pointer.clone(),
            kind,
        }
    }
}

impl From<ErrorKind> for Error {
    fn from(kind: ErrorKind) -> Error {
        Error::new(kind)
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Error {
        Error::new(ErrorKind::Io(e))
    }
}

impl From<crate::track::TrackError> for Error {
    fn from(e: crate::track::TrackError) -> Error {
        Error::new(ErrorKind::Track(Box::new(e)))
    }
}

/// Shorthand for results of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
