//! The textures a dispatch writes (as storage textures, or as attachments of the fragment
//! pass), and reading them back.

use super::device::{block_on_scope, map_read};
use super::formats::{COLOR_FORMAT, COUNTS_FORMAT, DEPTH_FORMAT, SURFACE_FORMAT, TargetFormats};
use crate::{Frame, GpuError, Result, SceneError, TargetError};

/// The textures one dispatch writes, as storage textures (or as attachments of the
/// fragment pass, [`Pass::Fragment`](super::Pass::Fragment)): colour (sRGB-encoded values in an
/// [`COLOR_FORMAT`] texture), depth ([`DEPTH_FORMAT`], distance along the unit ray, `+inf`
/// on a miss) and counters ([`COUNTS_FORMAT`](super::COUNTS_FORMAT): the primary ray's
/// steps and tape instructions, the shadow rays' steps and the shading's instructions).
/// The render's size is the colour target's. A surface plane of normals
/// and material ids ([`SURFACE_FORMAT`]) is written only where the targets have one
/// ([`RenderTargets::with_surface`]): a kernel for targets without it stores nothing
/// there.
///
/// Targets belong to the renderer's device: `encode` and `read_targets` refuse targets made
/// on another device, of the same `wgpu::Instance` or of another (a renderer from
/// [`Renderer::headless`](super::Renderer::headless) has an instance of its own, and needs
/// targets made on its [`device`](super::Renderer::device)).
///
/// The colour holds sRGB-encoded values in a linear format, because storage textures
/// cannot be sRGB: a caller that samples it should treat the values as sRGB (draw it
/// as-is into an sRGB-unaware pass, or copy it into an `Rgba8UnormSrgb` texture).
///
/// ```no_run
/// use sdfmarch::gpu::{COLOR_FORMAT, RenderTargets, Renderer};
/// use sdfmarch::wgpu;
///
/// # fn main() -> sdfmarch::Result<()> {
/// let renderer = Renderer::headless()?;
/// let device = renderer.device();
/// // The renderer's own three targets, which `Renderer::read_targets` reads back.
/// let all = RenderTargets::new(device, 640, 480)?;
/// // A texture of the caller's, drawn into and never read back: no depth or counter
/// // planes are allocated at its size.
/// let texture = device.create_texture(&wgpu::TextureDescriptor {
///     label: Some("scene"),
///     size: wgpu::Extent3d { width: 640, height: 480, depth_or_array_layers: 1 },
///     mip_level_count: 1,
///     sample_count: 1,
///     dimension: wgpu::TextureDimension::D2,
///     format: COLOR_FORMAT,
///     usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
///     view_formats: &[],
/// });
/// let view_only = RenderTargets::color_only(device, texture)?;
/// assert_eq!((view_only.width(), view_only.height()), (all.width(), all.height()));
/// assert!(view_only.depth().is_none());
/// // A G-buffer: normals and material ids as well, for a deferred pass of the caller's.
/// let gbuffer = RenderTargets::new(device, 640, 480)?.with_surface();
/// assert!(gbuffer.surface().is_some() && all.surface().is_none());
/// # Ok(())
/// # }
/// ```
#[derive(Clone, Debug)]
pub struct RenderTargets {
    /// The device the targets were made with, which must be the renderer's.
    device: wgpu::Device,
    color: wgpu::Texture,
    depth: wgpu::Texture,
    counts: wgpu::Texture,
    /// The normals and material ids: at the colour's size, or a placeholder.
    surface: wgpu::Texture,
    /// Whether depth and counts are at the colour's size, rather than placeholders.
    planes: bool,
    /// Whether the surface plane is at the colour's size, rather than a placeholder.
    surface_plane: bool,
}

impl RenderTargets {
    /// Creates all three targets, checking the size against the device's limits.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Result<RenderTargets> {
        RenderTargets::in_formats(device, width, height, TargetFormats::of(device))
    }

    /// [`RenderTargets::new`] in `formats`, the device's.
    pub(super) fn in_formats(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        formats: TargetFormats,
    ) -> Result<RenderTargets> {
        check_size(device, width, height)?;
        let plane = |label, format| plane(device, label, format, width, height, formats.attachments);
        Ok(RenderTargets {
            device: device.clone(),
            color: plane("sdfmarch color", COLOR_FORMAT),
            depth: plane("sdfmarch depth", DEPTH_FORMAT),
            counts: plane("sdfmarch counts", COUNTS_FORMAT),
            surface: surface_placeholder(device),
            planes: true,
            surface_plane: false,
        })
    }

    /// Uses a caller's colour texture, made on `device`, and creates depth and counter
    /// targets at its size, so that
    /// [`Renderer::read_targets`](super::Renderer::read_targets) can read all three. The
    /// texture must be [`COLOR_FORMAT`] with `STORAGE_BINDING` and, for the readback,
    /// `COPY_SRC`, one 2D image of one mip level and one layer; for the fragment pass,
    /// also `RENDER_ATTACHMENT`.
    pub fn with_color(device: &wgpu::Device, color: wgpu::Texture) -> Result<RenderTargets> {
        check_color(&color)?;
        if !color.usage().contains(wgpu::TextureUsages::COPY_SRC) {
            let needed_for = "to be read back (RenderTargets::color_only needs none)";
            return Err(GpuError::Target(TargetError::MissingUsage {
                usage: wgpu::TextureUsages::COPY_SRC,
                needed_for,
            })
            .into());
        }
        let own = RenderTargets::new(device, color.width(), color.height())?;
        Ok(RenderTargets { color, ..own })
    }

    /// Uses a caller's colour texture alone, made on `device`: depth and counters go to 1x1
    /// placeholders, so a view that is only drawn allocates nothing at its size. The
    /// texture must be [`COLOR_FORMAT`] with `STORAGE_BINDING`, one 2D image of one mip
    /// level and one layer. The fragment pass, which
    /// draws all three planes at one size, refuses these targets.
    pub fn color_only(device: &wgpu::Device, color: wgpu::Texture) -> Result<RenderTargets> {
        check_color(&color)?;
        check_size(device, color.width(), color.height())?;
        Ok(RenderTargets {
            device: device.clone(),
            depth: plane(device, "sdfmarch depth placeholder", DEPTH_FORMAT, 1, 1, false),
            counts: plane(device, "sdfmarch counts placeholder", COUNTS_FORMAT, 1, 1, false),
            surface: surface_placeholder(device),
            color,
            planes: false,
            surface_plane: false,
        })
    }

    /// Adds a surface plane at the targets' size ([`SURFACE_FORMAT`]: normals and
    /// material ids), which the kernel then writes and
    /// [`Renderer::read_targets`](super::Renderer::read_targets) reads back. A render into
    /// targets with a surface plane needs shading on (`RenderSettings::shading`), as a
    /// depth-only kernel finds no normals; the fragment pass does not draw one.
    pub fn with_surface(self) -> RenderTargets {
        let (w, h) = (self.width(), self.height());
        RenderTargets {
            surface: plane(&self.device, "sdfmarch surface", SURFACE_FORMAT, w, h, false),
            surface_plane: true,
            ..self
        }
    }

    /// Width in pixels: the render's.
    pub fn width(&self) -> u32 {
        self.color.width()
    }

    /// Height in pixels: the render's.
    pub fn height(&self) -> u32 {
        self.color.height()
    }

    /// The colour texture.
    pub fn color(&self) -> &wgpu::Texture {
        &self.color
    }

    /// The depth texture; `None` for [`RenderTargets::color_only`].
    pub fn depth(&self) -> Option<&wgpu::Texture> {
        self.planes.then_some(&self.depth)
    }

    /// The counter texture (steps, tape instructions); `None` for
    /// [`RenderTargets::color_only`].
    pub fn counts(&self) -> Option<&wgpu::Texture> {
        self.planes.then_some(&self.counts)
    }

    /// The surface plane (normals, material ids); `None` unless
    /// [`RenderTargets::with_surface`] added it.
    pub fn surface(&self) -> Option<&wgpu::Texture> {
        self.surface_plane.then_some(&self.surface)
    }

    /// Writes `frame` (the CPU path's, or a window of one) into the targets with its top
    /// left at pixel `origin`, through `queue`, on the targets' device: its colour, and
    /// its depth, counters and surface plane where the targets and the frame have them.
    /// So a program that draws the GPU's targets draws the CPU path's frames with the
    /// same code, as the example viewer does on a software adapter. A frame that passes
    /// the targets' edge is refused.
    pub fn write(&self, queue: &wgpu::Queue, frame: &Frame, origin: [u32; 2]) -> Result<()> {
        let (w, h) = (frame.width, frame.height);
        if origin[0] as u64 + w as u64 > self.width() as u64 || origin[1] as u64 + h as u64 > self.height() as u64 {
            let (size, image) = ([w, h], [self.width(), self.height()]);
            return Err(GpuError::Target(TargetError::RegionOutside { origin, size, image }).into());
        }
        let put = |texture: &wgpu::Texture, bytes: &[u8], texel: u32| {
            let origin = wgpu::Origin3d { x: origin[0], y: origin[1], z: 0 };
            queue.write_texture(
                wgpu::TexelCopyTextureInfo { origin, ..texture.as_image_copy() },
                bytes,
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(texel * w), rows_per_image: None },
                wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            );
        };
        put(&self.color, frame.color.as_raw(), 4);
        if self.planes {
            put(&self.depth, bytemuck::cast_slice(&frame.depth), 4);
            put(&self.counts, bytemuck::cast_slice(&frame.counts), 16);
        }
        if let (true, Some(normals), Some(materials)) = (self.surface_plane, &frame.normals, &frame.material_ids) {
            // The kernel's `store_surface`: the normal's bits, then the material id.
            let texels: Vec<u32> = normals
                .iter()
                .zip(materials)
                .flat_map(|(n, &m)| [n[0].to_bits(), n[1].to_bits(), n[2].to_bits(), m])
                .collect();
            put(&self.surface, bytemuck::cast_slice(&texels), 16);
        }
        Ok(())
    }

    /// The four textures the compute kernel binds, in the order of
    /// [`Binding::TEXTURES`](super::bindings::Binding::TEXTURES) (colour, depth, counters, surface),
    /// placeholders included, once the targets are known to be on `device`
    /// ([`same_device`]).
    pub(super) fn bound(&self, device: &wgpu::Device) -> Result<[&wgpu::Texture; 4]> {
        if !same_device(&self.device, device) {
            return Err(GpuError::Target(TargetError::OtherDevice).into());
        }
        Ok([&self.color, &self.depth, &self.counts, &self.surface])
    }

    /// Checks that the fragment pass can draw into the targets: a caller's colour texture
    /// needs `RENDER_ATTACHMENT` as well, and depth and counters need their full planes,
    /// since the attachments of a render pass all have one size.
    pub(super) fn check_attachments(&self) -> Result<()> {
        if !self.planes {
            let needed_for = "at the colour's size, which the fragment pass draws";
            return Err(GpuError::Target(TargetError::ColorOnly { needed_for }).into());
        }
        // The planes are attachments where the device has them (`TargetFormats`).
        if !self.depth.usage().contains(wgpu::TextureUsages::RENDER_ATTACHMENT) {
            return Err(GpuError::Target(TargetError::NoAttachment { format: DEPTH_FORMAT }).into());
        }
        if !self.color.usage().contains(wgpu::TextureUsages::RENDER_ATTACHMENT) {
            let (usage, needed_for) = (wgpu::TextureUsages::RENDER_ATTACHMENT, "for the fragment pass");
            return Err(GpuError::Target(TargetError::MissingUsage { usage, needed_for }).into());
        }
        if self.surface_plane {
            return Err(GpuError::Target(TargetError::SurfaceInFragmentPass).into());
        }
        Ok(())
    }
}

/// The 1x1 surface plane of targets that have none, which the kernel binds and does not
/// write.
fn surface_placeholder(device: &wgpu::Device) -> wgpu::Texture {
    plane(device, "sdfmarch surface placeholder", SURFACE_FORMAT, 1, 1, false)
}

/// A texture the kernel writes and a readback can copy; the fragment pass draws it as an
/// attachment where `attachment` is set.
fn plane(
    device: &wgpu::Device,
    label: &str,
    format: wgpu::TextureFormat,
    width: u32,
    height: u32,
    attachment: bool,
) -> wgpu::Texture {
    let attachment = if attachment { wgpu::TextureUsages::RENDER_ATTACHMENT } else { wgpu::TextureUsages::empty() };
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: attachment
            | wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    })
}

/// Checks that a caller's colour texture is one the kernel can write.
fn check_color(color: &wgpu::Texture) -> Result<()> {
    if color.format() != COLOR_FORMAT {
        return Err(GpuError::Target(TargetError::ColorFormat { expected: COLOR_FORMAT, found: color.format() }).into());
    }
    if !color.usage().contains(wgpu::TextureUsages::STORAGE_BINDING) {
        let (usage, needed_for) = (wgpu::TextureUsages::STORAGE_BINDING, "for the kernel to write it");
        return Err(GpuError::Target(TargetError::MissingUsage { usage, needed_for }).into());
    }
    // The kernel writes one 2D image, through a view of the whole texture.
    let (dimension, layers, mips, samples) =
        (color.dimension(), color.depth_or_array_layers(), color.mip_level_count(), color.sample_count());
    if dimension != wgpu::TextureDimension::D2 || layers != 1 || mips != 1 || samples != 1 {
        return Err(GpuError::Target(TargetError::NotOneImage { dimension, layers, mips, samples }).into());
    }
    Ok(())
}

/// Checks a target size against the device's limits.
pub(super) fn check_size(device: &wgpu::Device, width: u32, height: u32) -> Result<()> {
    let max = device.limits().max_texture_dimension_2d;
    for (what, v) in [("the target width", width), ("the target height", height)] {
        if v == 0 {
            return Err(SceneError::InvalidSetting { field: what.into(), reason: "must be positive".into() }.into());
        }
        if v > max {
            return Err(GpuError::DeviceLimit { what, value: v as u64, limit: max as u64 }.into());
        }
    }
    Ok(())
}

/// The contents of [`RenderTargets`], row-major from the top left.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Readback {
    /// RGBA8 bytes, sRGB-encoded.
    pub color: Vec<u8>,
    /// Distance along the unit ray; `+inf` on a miss.
    pub depth: Vec<f32>,
    /// Each pixel's counters, indexed by [`Counter`](crate::Counter).
    pub counts: Vec<[u32; 4]>,
    /// Unit normals (zero on a miss), from the surface plane where the targets have one.
    pub normals: Option<Vec<[f32; 3]>>,
    /// Material ids (`u32::MAX` on a miss), from the surface plane where the targets have
    /// one.
    pub material_ids: Option<Vec<u32>>,
}

/// Whether `a` and `b` are one device. wgpu compares devices by their ids, which each
/// `wgpu::Instance` counts on its own, so a device of another instance can compare equal
/// (and wgpu-core then panics on the other's resources). Errors, though, go to the error
/// scopes of the device that raised them: with a scope pushed on `a` and then one on `b`,
/// an error raised on `a` lands in `b`'s scope only where `b`'s scopes are `a`'s. The
/// error is a buffer with no usage, which every device refuses before it allocates
/// anything.
fn same_device(a: &wgpu::Device, b: &wgpu::Device) -> bool {
    if a != b {
        return false;
    }
    let outer = a.push_error_scope(wgpu::ErrorFilter::Validation);
    let inner = b.push_error_scope(wgpu::ErrorFilter::Validation);
    let _refused = a.create_buffer(&wgpu::BufferDescriptor {
        label: Some("sdfmarch device identity"),
        size: 4,
        usage: wgpu::BufferUsages::empty(),
        mapped_at_creation: false,
    });
    let on_b = pollster::block_on(inner.pop()).is_some();
    pollster::block_on(outer.pop());
    on_b
}

impl Readback {
    /// Copies the targets back (three, or four with a surface plane), and waits for them.
    pub(super) fn read(device: &wgpu::Device, queue: &wgpu::Queue, targets: &RenderTargets) -> Result<Readback> {
        if !targets.planes {
            return Err(GpuError::Target(TargetError::ColorOnly { needed_for: "to read back" }).into());
        }
        let bound = targets.bound(device)?;
        let bound = &bound[..if targets.surface_plane { 4 } else { 3 }];
        let (w, h) = (targets.width(), targets.height());
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sdfmarch readback") });
        let readbacks: Vec<(wgpu::Buffer, u32, u32)> = bound
            .iter()
            .map(|texture| {
                let texel = texture.format().block_copy_size(None).unwrap_or(4);
                let row = wgpu::util::align_to(w * texel, wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
                let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("sdfmarch readback"),
                    size: row as u64 * h as u64,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                encoder.copy_texture_to_buffer(
                    texture.as_image_copy(),
                    wgpu::TexelCopyBufferInfo {
                        buffer: &buffer,
                        layout: wgpu::TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(row),
                            rows_per_image: Some(h),
                        },
                    },
                    wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                );
                (buffer, row, texel)
            })
            .collect();
        queue.submit([encoder.finish()]);
        block_on_scope(scope)?;
        let mut planes = Vec::with_capacity(bound.len());
        for (buffer, row, texel) in &readbacks {
            let bytes = map_read(device, buffer, buffer.size())?;
            let tight_row = (w * texel) as usize;
            let mut tight = Vec::with_capacity(tight_row * h as usize);
            for r in 0..h as usize {
                tight.extend_from_slice(&bytes[r * *row as usize..][..tight_row]);
            }
            planes.push(tight);
        }
        let surface: Option<Vec<[u32; 4]>> = planes.get(3).map(|p| bytemuck::pod_collect_to_vec(p));
        let normals = surface.as_ref().map(|s| s.iter().map(|t| [0, 1, 2].map(|c| f32::from_bits(t[c]))).collect());
        let material_ids = surface.as_ref().map(|s| s.iter().map(|t| t[3]).collect());
        let counts = bytemuck::pod_collect_to_vec(&planes[2]);
        let depth = bytemuck::pod_collect_to_vec(&planes[1]);
        let color = std::mem::take(&mut planes[0]);
        Ok(Readback { color, depth, counts, normals, material_ids })
    }
}
