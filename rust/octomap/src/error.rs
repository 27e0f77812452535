//! Errors of the OctoMap bridge. Each says what was wrong with the input in
//! words a user of octomap_server can act on.

/// Anything that can go wrong reading, building or querying a tree.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OctomapError {
    /// A binary (max-likelihood) map where occupancy probabilities are needed.
    #[error("this is a binary map: the planner needs occupancy probabilities; subscribe to octomap_full (or save with octomap_saver -f map.ot), not octomap_binary / .bt")]
    BinaryMap,
    /// A tree type other than OcTree.
    #[error("unsupported tree id `{0}`: only OcTree maps are supported")]
    UnsupportedTreeId(String),
    /// The data ends before the tree it describes does.
    #[error("truncated map data: {0}")]
    Truncated(String),
    /// The data is not a well-formed tree.
    #[error("corrupt map data: {0}")]
    Corrupt(String),
    /// The stated resolution is unusable or disagrees with what is expected.
    #[error("resolution mismatch: {0}")]
    Resolution(String),
    /// A bad argument (NaN point, empty box, ...).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// OctoMap itself reported a failure.
    #[error("octomap: {0}")]
    Octomap(String),
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
}

pub type Result<T> = std::result::Result<T, OctomapError>;
