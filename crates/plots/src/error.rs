//! The error of drawing onto a plotters area, before a path is attached.

use plotters::drawing::DrawingAreaErrorKind;
use std::fmt;

/// An error while drawing onto a plotters drawing area (no path yet; it is
/// attached when the figure is saved).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DrawError {
    /// The figure's data is inconsistent.
    InvalidData(String),
    /// The backend failed (for example fonts unavailable or encoding).
    Backend(String),
}

impl fmt::Display for DrawError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DrawError::InvalidData(m) => write!(f, "invalid data: {m}"),
            DrawError::Backend(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for DrawError {}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawError::Backend(e.to_string())
    }
}
