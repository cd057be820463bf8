use rheodisk_neighbour::NeighbourError;

/// A quasi-static computation that cannot go on, with the numbers that say why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QuasistaticError {
    /// A parameter outside its allowed range.
    #[error("{field} = {value}: allowed is {allowed}")]
    OutOfRange {
        /// The parameter, e.g. `aqs.dgamma`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The minimiser stopped before the largest force fell below the tolerance.
    #[error(
        "{method} did not converge: largest force {max_force:.3e} after {iterations} iterations (tolerance {tolerance:.3e}), strain {strain:.6}"
    )]
    NotConverged {
        /// `"FIRE"` or `"conjugate gradients"`.
        method: &'static str,
        /// Iterations done.
        iterations: u64,
        /// Largest force `|F_i|` reached.
        max_force: f64,
        /// The tolerance asked for.
        tolerance: f64,
        /// Strain of the box.
        strain: f64,
    },
    /// The Hessian is the curvature at a minimum only: the packing given is not one.
    #[error(
        "the packing is not at an energy minimum: largest force {max_force:.3e} on disk {particle} exceeds the tolerance {tolerance:.3e}; minimise it first"
    )]
    NotMinimised {
        /// Largest force `|F_i|`.
        max_force: f64,
        /// The disk it acts on.
        particle: usize,
        /// The tolerance.
        tolerance: f64,
    },
    /// The Hessian without rattlers and translations is not positive
    /// definite: the packing is unstable or has floppy modes.
    #[error(
        "the Hessian of the {mobile} non-rattler disks is not positive definite (sparse Cholesky failed): the packing has floppy or unstable modes, G is undefined"
    )]
    NotPositiveDefinite {
        /// Non-rattler disks.
        mobile: usize,
    },
    /// Every disk is a rattler: there is no rigid network.
    #[error("all {n} disks are rattlers (fewer than 3 contacts): no rigid network, no modulus")]
    NoNetwork {
        /// Number of disks.
        n: usize,
    },
    /// Too many degrees of freedom for a dense eigen-decomposition.
    #[error(
        "dense eigen-decomposition of {dof} degrees of freedom asked for; at most {limit} are allowed (memory and time grow as dof^2 and dof^3)"
    )]
    TooLargeForDense {
        /// Degrees of freedom.
        dof: usize,
        /// The limit.
        limit: usize,
    },
    /// The eigen-decomposition failed to converge.
    #[error("the eigen-decomposition of the Hessian did not converge")]
    Eigen,
    /// A force or energy became NaN or infinite.
    #[error("non-finite {quantity} at strain {strain:.6}")]
    NonFinite {
        /// What.
        quantity: &'static str,
        /// Strain.
        strain: f64,
    },
    /// The neighbour list cannot be built.
    #[error(transparent)]
    Neighbour(#[from] NeighbourError),
}
