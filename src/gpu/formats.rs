//! The targets' texture formats, and what a device does with them: which it has as
//! storage textures and attachments, tried one at a time.

use crate::{GpuError, Result};

/// The colour target's format, `Rgba8Unorm`: sRGB-encoded values, as storage textures
/// cannot be sRGB.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// The depth target's format, `R32Float`: distance along the unit ray, `+inf` on a miss.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// The per-pixel counters' format, `Rgba32Uint`: the primary ray's steps and tape
/// instructions, then the shadow rays' steps and the shading's instructions, in the order
/// of [`Counter`](crate::Counter). WebGPU has it as a storage texture everywhere, where it
/// has `Rg32Uint` only as a feature (OpenGL lacks it).
pub const COUNTS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
/// The surface plane's format, `Rgba32Uint`: the bits of the unit normal's three `f32`
/// components (zero on a miss), then the material id (`u32::MAX` on a miss). Read it
/// with [`Renderer::read_targets`](super::Renderer::read_targets), which decodes it into
/// [`Readback::normals`](super::Readback::normals) and
/// [`Readback::material_ids`](super::Readback::material_ids).
pub const SURFACE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;

/// The storage textures the compute kernel binds: colour, depth, counters and surface.
const TARGETS: u32 = 4;

/// What a device does with the targets' formats, each tried alone in an error scope (the
/// device has no call that says so without its adapter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct TargetFormats {
    /// Whether the targets' planes can be attachments, as the fragment pass draws them:
    /// OpenGL renders to no `R32Float` texture.
    pub attachments: bool,
}

impl TargetFormats {
    /// Tries the formats on `device`.
    pub fn of(device: &wgpu::Device) -> TargetFormats {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let _probe = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("sdfmarch attachment check"),
            size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let attachments = pollster::block_on(scope.pop()).is_none();
        TargetFormats { attachments }
    }
}

/// Whether `device` has write-only storage textures of `format` in the compute stage.
fn has_storage(device: &wgpu::Device, format: wgpu::TextureFormat) -> bool {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let _probe = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("sdfmarch support check"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format,
                view_dimension: wgpu::TextureViewDimension::D2,
            },
            count: None,
        }],
    });
    pollster::block_on(scope.pop()).is_none()
}

/// Whether `device` has what every kernel needs: four storage textures in the compute
/// stage, and write-only storage textures of the target formats, each tried alone, so that
/// the error names the one missing; and what the device does with the formats.
pub(super) fn check_support(device: &wgpu::Device) -> Result<TargetFormats> {
    let limit = device.limits().max_storage_textures_per_shader_stage;
    if limit < TARGETS {
        return Err(GpuError::DeviceLimit {
            what: "storage textures per shader stage",
            value: TARGETS as u64,
            limit: limit as u64,
        }
        .into());
    }
    let targets = [
        (COLOR_FORMAT, "colour target"),
        (DEPTH_FORMAT, "depth target"),
        (COUNTS_FORMAT, "counters"),
        (SURFACE_FORMAT, "surface plane"),
    ];
    for (format, target) in targets {
        if !has_storage(device, format) {
            return Err(GpuError::Unsupported { format, target }.into());
        }
    }
    Ok(TargetFormats::of(device))
}
