//! The crate's errors: one top-level [`Error`] over an error type for each area (the
//! scene, files, the GPU), each naming what was wrong and where, and keeping its source.

use crate::scene::{MaterialId, NodeId};

/// Everything that can go wrong. Each area has its own type; `?` converts.
///
/// ```
/// use sdfmarch::glam::Vec3;
/// use sdfmarch::scene::{Material, Primitive, Scene};
/// use sdfmarch::{Error, SceneError};
///
/// let mut scene = Scene::new();
/// let red = scene.add_material(Material::new(Vec3::ONE)).unwrap();
/// let err = scene.add_primitive(Primitive::Sphere { radius: -1.0 }, red).unwrap_err();
/// assert!(matches!(&err, Error::Scene(SceneError::InvalidNode { field, .. }) if field == "radius"));
/// assert_eq!(err.to_string(), "node 0: `radius` must not be negative, not -1");
/// ```
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A scene, camera, lighting or setting that is out of range.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A file that could not be read, parsed or written.
    #[error(transparent)]
    File(#[from] FileError),
    /// The GPU: no adapter, a device limit, a shader or a wgpu error.
    #[error(transparent)]
    Gpu(#[from] GpuError),
}

/// A scene, or the view and settings it is rendered with, that is out of range.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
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
    /// A handle made by another scene: not this one, nor one it was cloned from before
    /// the node or material existed (a clone's own handles are refused by its original).
    #[error("{what} refers to {target} of another scene: a scene takes only its own handles")]
    ForeignHandle {
        /// Where the handle was used.
        what: String,
        /// The handle.
        target: String,
    },
    /// The scene has no roots, so nothing to draw.
    #[error("the scene has no roots")]
    NoRoots,
    /// A camera, lighting or render setting is out of range.
    #[error("{field} {reason}")]
    InvalidSetting {
        /// The offending field, such as `camera.fov_y_degrees`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The tile lists of a view hold more entries than
    /// [`TileLists::MAX_ENTRIES`](crate::compile::TileLists::MAX_ENTRIES).
    #[error(
        "the tile lists of this view need at least {needed} entries, more than the limit of {limit}: \
         a smaller image, or fewer objects overlapping on the screen, needs fewer"
    )]
    TileListsTooLarge {
        /// How many the lists had reached when they were refused.
        needed: u64,
        /// The limit.
        limit: u64,
    },
    /// The compiled tape exceeds a size the crate can encode.
    #[error("the tape needs at least {needed} {what}, more than the limit of {limit}")]
    TapeTooLarge {
        /// What overflowed.
        what: &'static str,
        /// How many were needed, or, where the compile stopped counting as it passed the
        /// limit, how many it had reached: more than `limit` either way.
        needed: u64,
        /// The limit.
        limit: u64,
    },
}

/// A file that could not be read, parsed or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// Reading or writing the file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A scene file that is not valid JSON, or a value of the wrong type or shape.
    #[cfg(feature = "json")]
    #[error("line {line}, column {column}{}: {message}", at_path(json_path))]
    Syntax {
        /// JSON path of the offending value, such as `nodes[3].primitive`, where the parser
        /// got that far (empty otherwise).
        json_path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message, without its position.
        message: String,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// A scene file that parsed but does not describe a valid scene.
    #[error("{json_path}: {reason}")]
    Invalid {
        /// JSON path of the offending value, such as `nodes[3].primitive.radius`.
        json_path: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Encoding or writing an image failed.
    #[error("{path}: {source}")]
    Image {
        /// The file.
        path: String,
        /// The encoder's error.
        #[source]
        source: image::ImageError,
    },
    /// Encoding or writing an OpenEXR file failed.
    #[cfg(feature = "exr")]
    #[error("{path}: {source}")]
    Exr {
        /// The file.
        path: String,
        /// The encoder's error.
        #[source]
        source: exr::error::Error,
    },
}

#[cfg(feature = "json")]
fn at_path(path: &str) -> String {
    if path.is_empty() { String::new() } else { format!(", at `{path}`") }
}

/// The GPU: no adapter, a device limit, a shader that does not validate, or a wgpu error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GpuError {
    /// No GPU adapter could be found.
    #[error(
        "no GPU adapter found ({0}); on a machine without a GPU, install a software Vulkan driver \
         (`apt-get install mesa-vulkan-drivers`) or use the CPU path"
    )]
    NoAdapter(#[source] wgpu::RequestAdapterError),
    /// The adapter refused to create a device.
    #[error("could not create a GPU device: {0}")]
    RequestDevice(#[source] wgpu::RequestDeviceError),
    /// The device lacks something the kernel needs, named here (write-only storage
    /// textures of a target's format); found by [`Renderer::new`](crate::gpu::Renderer::new)
    /// before anything is built.
    #[error(
        "this device cannot run the kernel: it has no {0}; render on the CPU path instead \
         (`cpu::render`, or `render --device cpu`)"
    )]
    Unsupported(String),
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
    /// On a software adapter (llvmpipe), a frame whose longest pixel could run more loop
    /// iterations than the driver allows, even with the interpreter unrolled: it would
    /// end that pixel's loops early and draw it wrong.
    #[error(
        "a pixel of this frame could run {worst} loop iterations, past the {limit} that llvmpipe allows even \
         unrolled; render it with the CPU path (`cpu::render`, `render --device cpu`), or with fewer steps or objects"
    )]
    LoopLimit {
        /// The worst case of one pixel, in interpreter instructions.
        worst: u64,
        /// What the most unrolled interpreter covers.
        limit: u64,
    },
    /// A render or prepare before any scene was uploaded.
    #[error("no scene is uploaded: call `Renderer::upload` first")]
    NothingUploaded,
    /// A caller's texture that the renderer cannot use, or a read of a target it lacks.
    #[error("render target: {0}")]
    Target(String),
    /// A wgpu validation or out-of-memory error, caught with an error scope. On a lost
    /// device every call ends in one (its objects are invalid): a renderer made anew on a
    /// new device, with the scene uploaded again, draws what it drew before.
    #[error("wgpu: {}", describe(.0))]
    Wgpu(#[source] wgpu::Error),
    /// Waiting for the device failed.
    #[error("waiting for the device: {0}")]
    Poll(#[source] wgpu::PollError),
    /// Mapping a readback buffer failed.
    #[error("reading back from the device: {0}")]
    Map(#[source] wgpu::BufferAsyncError),
    /// Reading a mapped readback buffer failed.
    #[error("reading back from the device: {0}")]
    MapRange(#[source] wgpu::MapRangeError),
}

/// Shorthand for results with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A wgpu error's own description, which its `Display` leaves out.
fn describe(e: &wgpu::Error) -> String {
    match e {
        wgpu::Error::Validation { description, .. } | wgpu::Error::Internal { description, .. } => {
            description.trim().to_string()
        }
        other => other.to_string(),
    }
}
