use rheodisk_neighbour::NeighbourError;

/// A step that cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrateError {
    /// A position, velocity or force became NaN or infinite.
    #[error(
        "non-finite {quantity} of particle {particle} at step {step}, strain {strain:.6}: the run blew up (try a smaller dt)"
    )]
    NonFinite {
        /// `"force"`, `"velocity"` or `"position"`.
        quantity: &'static str,
        /// Particle index.
        particle: usize,
        /// Step at which it was detected.
        step: u64,
        /// Strain at that step.
        strain: f64,
    },
    /// A particle moved further in one step than the list skin allows.
    #[error(
        "particle {particle} moved {displacement:.4} in one step at step {step}, strain {strain:.6} (at most {limit:.4} is safe): the run exploded (try a smaller dt)"
    )]
    Exploded {
        /// Particle index.
        particle: usize,
        /// Displacement in that step.
        displacement: f64,
        /// The largest safe displacement.
        limit: f64,
        /// Step.
        step: u64,
        /// Strain.
        strain: f64,
    },
    /// A drive the box cannot take.
    #[error(transparent)]
    Boundary(#[from] rheodisk_boundary::BoundaryError),
    /// The neighbour list cannot be built.
    #[error(transparent)]
    Neighbour(#[from] NeighbourError),
    /// The implicit damping solve did not converge.
    #[error(
        "implicit damping solve did not converge at step {step}: residual {residual:.3e} after {iterations} iterations"
    )]
    NotConverged {
        /// Step.
        step: u64,
        /// Iterations done.
        iterations: usize,
        /// Relative residual reached.
        residual: f64,
    },
    /// A setting outside its allowed range.
    #[error("{name} = {value} is not allowed: {allowed}")]
    BadSetting {
        /// The setting's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// Particle arrays of different lengths or an empty system.
    #[error("inconsistent particle arrays: {what}")]
    BadState {
        /// What is wrong.
        what: &'static str,
    },
}
