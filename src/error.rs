//! The crate's error type.

use crate::scene::{MaterialId, NodeId};

/// Everything that can go wrong, each naming what was wrong and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A node's parameter is out of range.
    #[error("node {node}: `{field}` {reason}")]
    InvalidNode {
        /// The offending node.
        node: NodeId,
        /// The offending field, such as `radius` or `transform.scale`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A material's parameter is out of range.
    #[error("material {material}: `{field}` {reason}")]
    InvalidMaterial {
        /// The offending material.
        material: MaterialId,
        /// The offending field.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A handle that does not belong to the scene (or to an earlier point in it).
    #[error("{what} refers to {target}, which is not in the scene")]
    UnknownHandle {
        /// Where the handle was used.
        what: String,
        /// The handle.
        target: String,
    },
    /// The scene has nothing to draw.
    #[error("the scene has no roots")]
    EmptyScene,
    /// A camera, lighting or render setting is out of range.
    #[error("{field} {reason}")]
    InvalidSetting {
        /// The offending field, such as `camera.fov_y`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A scene file that parsed but does not describe a valid scene.
    #[error("{path}: {reason}")]
    SceneFile {
        /// JSON path of the offending value, such as `nodes[3].primitive.radius`.
        path: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A scene file that is not valid JSON, or does not have the expected shape.
    #[error("line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// The compiled tape exceeds a size the crate or the device can hold.
    #[error("the tape needs {needed} {what}, more than the limit of {limit}")]
    TapeTooLarge {
        /// What overflowed.
        what: &'static str,
        /// How many were needed.
        needed: u64,
        /// The limit.
        limit: u64,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Encoding an image failed.
    #[error("{path}: {message}")]
    Image {
        /// The file.
        path: String,
        /// The encoder's message.
        message: String,
    },
    /// No GPU adapter could be found.
    #[error(
        "no GPU adapter found ({0}); on a machine without a GPU, install a software Vulkan driver \
         (`apt-get install mesa-vulkan-drivers`) or use the CPU path"
    )]
    NoAdapter(String),
    /// The adapter refused to create a device.
    #[error("could not create a GPU device: {0}")]
    RequestDevice(String),
    /// A request exceeds a limit of the device.
    #[error("{what} is {value}, over the device limit of {limit}")]
    DeviceLimit {
        /// What was too large.
        what: &'static str,
        /// The requested value.
        value: u64,
        /// The device's limit.
        limit: u64,
    },
    /// The assembled WGSL failed to parse or validate.
    #[error("WGSL error in {file} at line {line}, column {column}: {message}")]
    Shader {
        /// The source file (under `shaders/`) the error points into.
        file: String,
        /// 1-based line in that file.
        line: usize,
        /// 1-based column.
        column: usize,
        /// naga's message.
        message: String,
    },
    /// A wgpu validation or out-of-memory error, caught with an error scope.
    #[error("GPU error: {0}")]
    Gpu(String),
}

/// Shorthand for results with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
