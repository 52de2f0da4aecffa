//! The one error type: bad input, never a numerical outcome.
//!
//! A goal that cannot be reached, or a solve that does not converge, is a
//! [`Status`](crate::Status) of the [`Solution`](crate::Solution), not an
//! error. Errors are for input that cannot be used as given: a file that does
//! not parse, a link that is not there, a joint type the engine does not model,
//! a value out of range. Every variant names the file (or `<string>` for text
//! passed in directly) and the item that is wrong.

use std::path::Path;

/// Everything that can be wrong with the input to edmik.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read.
    #[error("{path}: cannot read file: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A URDF file is not valid XML or not valid URDF.
    #[error("{path}: not a valid URDF: {message}")]
    Urdf {
        /// The file.
        path: String,
        /// What the parser said.
        message: String,
    },
    /// A link named as the base or the tip of the chain does not exist.
    #[error("{path}: no link named `{link}` (links: {available})")]
    MissingLink {
        /// The file.
        path: String,
        /// The missing link.
        link: String,
        /// The links that do exist, comma-separated.
        available: String,
    },
    /// The tip link is not below the base link in the kinematic tree.
    #[error("{path}: link `{tip}` is not below link `{base}`: no chain joins them")]
    NotBelow {
        /// The file.
        path: String,
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// A joint on the chain is of a type the engine does not model.
    #[error(
        "{path}: joint `{joint}` is {kind}: only revolute, continuous and fixed joints are supported on the chain"
    )]
    UnsupportedJoint {
        /// The file.
        path: String,
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A joint on the chain has values that cannot be used.
    #[error("{path}: joint `{joint}`: {reason}")]
    InvalidJoint {
        /// The file.
        path: String,
        /// The joint.
        joint: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A link on the chain has collision geometry that cannot be used, or the
    /// URDF's links and joints do not form a tree.
    #[error("{path}: link `{link}`: {reason}")]
    InvalidLink {
        /// The file.
        path: String,
        /// The link.
        link: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A scene file does not parse or has a value that cannot be used.
    #[error("{path}: {message}")]
    Scene {
        /// The scene file.
        path: String,
        /// What is wrong, naming the field.
        message: String,
    },
    /// A value passed to the library or the command line is out of range.
    #[error("invalid input: {0}")]
    Invalid(String),
}

impl Error {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.display().to_string(),
            source,
        }
    }
}

/// The largest coordinate or length edmik takes, metres (robot geometry,
/// obstacles, goals, margins). Beyond it the collision checks lose the
/// precision a clearance needs (a 10¹⁰ m box already moves the answers) and
/// eventually fail; no robot cell comes near it.
pub const MAX_LENGTH: f64 = 1e6;

/// The longest time budget edmik takes, milliseconds (about 11.6 days).
pub const MAX_BUDGET_MS: f64 = 1e9;

/// `Result` with edmik's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
