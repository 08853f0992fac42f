//! Errors.

/// A parameter out of range; the message names the estimator and parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("estimator `{estimator}`: parameter `{param}` {rule}")]
pub struct ParamError {
    /// Estimator name.
    pub estimator: &'static str,
    /// Parameter name.
    pub param: &'static str,
    /// What is allowed, with the value given.
    pub rule: String,
}

impl ParamError {
    /// Builds the error.
    pub fn new(estimator: &'static str, param: &'static str, rule: impl Into<String>) -> Self {
        ParamError { estimator, param, rule: rule.into() }
    }
}

/// Why an estimator could not run or a configuration could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EstimatorError {
    /// Invalid parameters.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// An unknown estimator name; lists the valid names and the closest one.
    #[error("unknown estimator `{name}`{hint}; valid estimators: {valid}")]
    UnknownEstimator {
        /// The name given.
        name: String,
        /// ", did you mean `x`?" or empty.
        hint: String,
        /// Comma-separated valid names.
        valid: String,
    },
    /// A configuration (TOML or `name:key=value`) could not be read.
    #[error("estimator `{name}`: {message}")]
    BadConfig {
        /// The estimator name.
        name: String,
        /// What is wrong (e.g. the unknown field and the allowed ones).
        message: String,
    },
    /// The criterion has no usable beam at the start position.
    #[error("the criterion has no usable beam at the start position ({x:.3}, {y:.3})")]
    NoData {
        /// Start x, inches.
        x: f64,
        /// Start y, inches.
        y: f64,
    },
    /// An argmin solver failed in a way that is not a search outcome.
    #[error("argmin solver failed: {0}")]
    Solver(String),
}
