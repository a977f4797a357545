//! What can go wrong in the grid filter, one enum per operation so that
//! callers and tests can match on the cause.

/// A filter step found nothing to keep. The PDF it was given is left as it
/// was: a divergence is reported, never turned into NaN.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Divergence {
    /// The product of prior and likelihoods is zero in every cell.
    #[error("no cell is consistent with the prior and the readings")]
    NoConsistentCell,
    /// Prediction moved all probability mass out of the field.
    #[error("prediction moved all probability mass out of the field")]
    MassLeftField,
    /// The PDF was made for a grid with another number of cells: a caller
    /// bug, reported like a divergence so that no filter step can panic.
    #[error("PDF of {pdf} cells given to a filter step on {grid} cells")]
    GridMismatch { pdf: usize, grid: usize },
}

/// Why a [`GridSpec`](protocol::GridSpec) cannot be used.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GridError {
    /// A bound is NaN or infinite.
    #[error("grid bounds must be finite")]
    NonFinite,
    /// `x_max <= x_min` or `y_max <= y_min`.
    #[error("grid extent must be positive in x and y")]
    EmptyExtent,
    /// `nx` or `ny` is zero, or the grid is too large to allocate sanely.
    #[error("grid of {nx} x {ny} cells: each side must be >= 1, at most {max} cells")]
    CellCount { nx: u32, ny: u32, max: usize },
}

/// Why a vector of weights cannot become a PDF.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PdfError {
    /// The weights do not match the grid's cell count.
    #[error("{found} weights for a grid of {expected} cells")]
    Length { found: usize, expected: usize },
    /// A weight is negative, NaN or infinite.
    #[error("weight {value} of cell {cell} is not a finite non-negative number")]
    BadWeight { cell: usize, value: f64 },
    /// The weights sum to zero: there is nothing to normalise.
    #[error("the weights sum to zero")]
    ZeroMass,
}

/// Why a [`TargetModel`](protocol::model::TargetModel) cannot
/// be turned into a predictor.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PredictError {
    /// The drift is NaN or infinite.
    #[error("target drift must be finite")]
    Drift,
    /// The noise sigma is negative, NaN or infinite.
    #[error("target sigma {0} must be finite and non-negative")]
    Sigma(f64),
}
