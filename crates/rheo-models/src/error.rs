//! The error type of the crate.

use thiserror::Error;

/// Everything that can go wrong in `rheo-models`. Variants carry the numbers
/// that explain them.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The data set has no points.
    #[error("the data set is empty")]
    Empty,
    /// Two columns that must have one entry per point differ in length.
    #[error("column `{field}` has {found} entries, expected {expected}")]
    LengthMismatch {
        /// Name of the offending column.
        field: &'static str,
        /// Length of the first column.
        expected: usize,
        /// Length of the offending column.
        found: usize,
    },
    /// A value is NaN or infinite.
    #[error("non-finite value in `{field}` at point {index}")]
    NonFinite {
        /// Index of the point.
        index: usize,
        /// Name of the column.
        field: &'static str,
    },
    /// A shear rate is zero or negative where the model or a log-scale fit
    /// needs it positive.
    #[error("shear rate at point {index} is {value}, must be positive")]
    NonPositiveRate {
        /// Index of the point.
        index: usize,
        /// The offending rate.
        value: f64,
    },
    /// A value must be positive (a standard error, a stress in a log-space fit).
    #[error("`{field}` at point {index} is {value}, must be positive")]
    NonPositive {
        /// Index of the point.
        index: usize,
        /// Name of the column.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Not enough points to determine the parameters (at least
    /// `params + 1` are needed, so that the residual has a degree of freedom).
    #[error("{points} points are too few for {params} parameters (need at least {})", params + 1)]
    TooFewPoints {
        /// Number of data points (residuals).
        points: usize,
        /// Number of parameters.
        params: usize,
    },
    /// Fewer distinct values of the control variable than parameters: the
    /// parameters are not determined (four stresses at one rate fix no
    /// flow index).
    #[error(
        "{distinct} distinct x values (rates) are too few for {params} parameters (need at least {params})"
    )]
    TooFewDistinct {
        /// Distinct `x` values.
        distinct: usize,
        /// Number of parameters.
        params: usize,
    },
    /// A parameter vector or bound list has the wrong length.
    #[error("expected {expected} parameters, got {found}")]
    WrongParamCount {
        /// Number the model has.
        expected: usize,
        /// Number given.
        found: usize,
    },
    /// A bound with `lower > upper` or a NaN end.
    #[error("bound {index} is [{lower}, {upper}]")]
    InvalidBound {
        /// Parameter index.
        index: usize,
        /// Lower end.
        lower: f64,
        /// Upper end.
        upper: f64,
    },
    /// A model or option parameter outside its allowed range.
    #[error("parameter `{name}` = {value} is outside its allowed range")]
    InvalidParameter {
        /// Name of the parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The residuals are not finite at the starting point.
    #[error("residual {index} is not finite at the starting point {params:?}")]
    NonFiniteStart {
        /// Index of the first non-finite residual.
        index: usize,
        /// The (bound-projected) starting parameters.
        params: Vec<f64>,
    },
    /// The Jacobian has a non-finite entry at a point where the residuals
    /// are finite (a model derivative that diverges there).
    #[error("Jacobian entry ({row}, {param}) is not finite at {params:?}")]
    NonFiniteJacobian {
        /// Residual index.
        row: usize,
        /// Parameter index.
        param: usize,
        /// The parameters.
        params: Vec<f64>,
    },
    /// The solver hit its iteration limit.
    #[error(
        "not converged after {iterations} iterations (chi2 = {chi2}, scaled gradient = {gradient})"
    )]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Sum of squared (weighted) residuals at the last point.
        chi2: f64,
        /// Largest cosine between the residual and a Jacobian column.
        gradient: f64,
    },
    /// A model name that does not exist.
    #[error("unknown model `{name}`; allowed: {}", allowed.join(", "))]
    UnknownModel {
        /// The name asked for.
        name: String,
        /// The names that exist.
        allowed: &'static [&'static str],
    },
    /// An interval or grid that is empty or reversed.
    #[error("invalid interval [{lower}, {upper}]")]
    InvalidInterval {
        /// Lower end.
        lower: f64,
        /// Upper end.
        upper: f64,
    },
    /// A parameter name that the model (or joint fit) does not have.
    #[error("unknown parameter `{name}`; allowed: {}", allowed.join(", "))]
    UnknownParameter {
        /// The name given.
        name: String,
        /// The parameter names of the fit.
        allowed: Vec<String>,
    },
    /// A parameter given twice, or both fixed and bounded.
    #[error("parameter `{name}` is given twice ({what})")]
    DuplicateParameter {
        /// The parameter name.
        name: String,
        /// Where (`start`, `fixed`, `bound`).
        what: &'static str,
    },
    /// Every parameter is fixed: nothing is left to fit.
    #[error("all {params} parameters are fixed: nothing to fit")]
    AllFixed {
        /// Number of parameters.
        params: usize,
    },
    /// A text specification (`name=value`, `lower:upper`) that does not parse.
    #[error("`{text}` is not {expected}")]
    InvalidSpec {
        /// The text given.
        text: String,
        /// What was expected, with an example.
        expected: &'static str,
    },
    /// The ODE integrator could not keep the error within tolerance.
    #[error("ODE step size underflow at t = {t} (h = {step})")]
    StepSizeUnderflow {
        /// Time reached.
        t: f64,
        /// Step size that was too small.
        step: f64,
    },
    /// The ODE integrator exceeded its step budget.
    #[error("ODE integration stopped after {steps} steps at t = {t}")]
    TooManySteps {
        /// Steps taken.
        steps: usize,
        /// Time reached.
        t: f64,
    },
    /// The ODE state became non-finite.
    #[error("ODE state is not finite at t = {t}")]
    OdeNonFinite {
        /// Time reached.
        t: f64,
    },
}

/// Result type of the crate.
pub type Result<T> = std::result::Result<T, ModelError>;
