//! The crate's one error type. Every variant names the output file it was about.

use std::path::PathBuf;

/// What can go wrong while making a figure.
///
/// Every variant carries the path of the output file, so a message read in a log says which
/// figure failed (`out/fig3.png: invalid input: panel 2, series "u": x has 10 points, y has 9`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// The data or the layout asked for cannot be drawn (length mismatch, zero size, too many
    /// panels for the grid, zero bins, ...). Nothing is written.
    #[error("{}: invalid input: {message}", path.display())]
    InvalidInput {
        /// The figure that was to be written.
        path: PathBuf,
        /// What is wrong, naming the offending panel / series / argument.
        message: String,
    },
    /// The embedded font could not be registered with the renderer (a build defect).
    #[error("{}: the embedded font could not be loaded", path.display())]
    Font {
        /// The figure that was to be written.
        path: PathBuf,
    },
    /// The renderer failed while drawing.
    #[error("{}: drawing failed: {message}", path.display())]
    Draw {
        /// The figure that was to be written.
        path: PathBuf,
        /// The renderer's message.
        message: String,
    },
    /// The rendered image could not be encoded as PNG.
    #[error("{}: PNG encoding failed: {message}", path.display())]
    Encode {
        /// The figure that was to be written.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// The file (or its parent folder) could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Io {
        /// The figure that was to be written.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
}
