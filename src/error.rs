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
    /// The tile lists of a view hold more entries than their limit, 2^31.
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
    /// The device has no write-only storage textures of a format the kernel writes; found
    /// by [`Renderer::new`](crate::gpu::Renderer::new) before anything is built.
    #[error(
        "this device cannot run the kernel: it has no write-only storage textures of {format:?}, for the {target}; \
         render on the CPU path instead (`cpu::render`, or `render --device cpu`)"
    )]
    Unsupported {
        /// The format.
        format: wgpu::TextureFormat,
        /// The target that needs it: "colour target", "depth target", "surface plane" or
        /// "counters".
        target: &'static str,
    },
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
    /// Targets, or a region of them, that the renderer cannot use as asked.
    #[error("render target: {0}")]
    Target(#[from] TargetError),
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

/// Targets that a render cannot use as asked ([`GpuError::Target`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TargetError {
    /// A caller's colour texture of another format than the kernel writes.
    #[error("the colour target must be {expected:?}, not {found:?}")]
    ColorFormat {
        /// [`COLOR_FORMAT`](crate::gpu::COLOR_FORMAT).
        expected: wgpu::TextureFormat,
        /// The texture's.
        found: wgpu::TextureFormat,
    },
    /// A caller's colour texture without a usage that the call needs.
    #[error("the colour target needs {usage:?} {needed_for}")]
    MissingUsage {
        /// The usage.
        usage: wgpu::TextureUsages,
        /// What needs it.
        needed_for: &'static str,
    },
    /// A caller's colour texture that is not one 2D image of one mip level, one layer and
    /// one sample.
    #[error(
        "the colour target must be one 2D image of one mip level and one layer, not {dimension:?} with {layers} \
         layers, {mips} mip levels and {samples} samples"
    )]
    NotOneImage {
        /// Its dimension.
        dimension: wgpu::TextureDimension,
        /// Its array layers.
        layers: u32,
        /// Its mip levels.
        mips: u32,
        /// Its samples.
        samples: u32,
    },
    /// Targets made on another device than the renderer's.
    #[error("the targets were made on another device than the renderer's")]
    OtherDevice,
    /// Colour-only targets ([`RenderTargets::color_only`](crate::gpu::RenderTargets::color_only)),
    /// where the call needs depth and counters.
    #[error("colour-only targets have no depth or counters {needed_for}: use RenderTargets::with_color")]
    ColorOnly {
        /// What needs them.
        needed_for: &'static str,
    },
    /// A device that renders to no attachment of the format the fragment pass draws into.
    #[error(
        "this device renders to no {format:?} attachment, which the fragment pass draws depth into: use the \
         compute pass (Pass::Compute), which needs none"
    )]
    NoAttachment {
        /// The format.
        format: wgpu::TextureFormat,
    },
    /// A surface plane, which the fragment pass does not draw.
    #[error("the fragment pass draws no surface plane: use targets without RenderTargets::with_surface")]
    SurfaceInFragmentPass,
    /// A surface plane in a depth-only render (shading off), which finds no normals or
    /// materials.
    #[error("the surface plane holds normals and materials, which a depth-only render (shading off) does not find")]
    SurfaceWithoutShading,
    /// A region that passes the image's edge.
    #[error(
        "a region of {} x {} from pixel ({}, {}) passes the {} x {} image",
        size[0], size[1], origin[0], origin[1], image[0], image[1]
    )]
    RegionOutside {
        /// The region's first pixel.
        origin: [u32; 2],
        /// Its width and height.
        size: [u32; 2],
        /// The image's width and height.
        image: [u32; 2],
    },
    /// A readback whose size is not its targets' (wgpu returned another size).
    #[error("the {plane} readback has {found} bytes, not {expected}")]
    ReadbackSize {
        /// The plane.
        plane: &'static str,
        /// The bytes expected.
        expected: usize,
        /// The bytes read.
        found: usize,
    },
}
