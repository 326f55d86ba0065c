//! The crate's error type: what went wrong, in which file, where in its JSON.

use std::fmt;
use std::path::{Path, PathBuf};

/// An error reading, resampling or writing an asset.
///
/// Displays as one line: `FILE: JSON.PATH: message`, for example
/// `walk.gltf: animations[0].samplers[2].output: accessors[7] has 5 elements, expected 3`.
#[derive(Debug)]
pub struct Error {
    /// The file concerned, when known.
    pub file: Option<PathBuf>,
    /// The JSON path inside the asset, when the problem is inside it.
    pub pointer: Option<String>,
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
    /// The requested operation or output is not possible.
    #[error("{0}")]
    Usage(String),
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
    pub fn invalid(pointer: impl Into<String>, message: impl Into<String>) -> Error {
        Error::new(ErrorKind::Invalid(message.into())).at(pointer)
    }

    /// Sets the JSON path if none is set yet.
    pub fn at(mut self, pointer: impl Into<String>) -> Error {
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
        if let Some(pointer) = &self.pointer {
            write!(f, "{pointer}: ")?;
        }
        // Keep the message on one line whatever the source said.
        let msg = self.kind.to_string();
        let mut first = true;
        for line in msg.lines().map(str::trim).filter(|l| !l.is_empty()) {
            if !first {
                f.write_str(" ")?;
            }
            f.write_str(line)?;
            first = false;
        }
        Ok(())
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.kind.source()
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
