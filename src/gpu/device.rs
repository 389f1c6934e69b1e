//! The device around the renderer: a headless one where the caller has none, error
//! scopes turned into `Result`s, buffer reads, and the bind group layout every kernel
//! shares.

use super::config::GpuConfig;
use super::kernel::Pass;
use super::targets::{COLOR_FORMAT, COUNTS_FORMAT, DEPTH_FORMAT, SURFACE_FORMAT, WIDE_COUNTS_FORMAT};
use crate::{GpuError, Result};

/// The first adapter wgpu finds on Vulkan, Metal or DirectX 12, else on OpenGL (or on
/// the backends that `WGPU_BACKEND` names), and a device on it with timestamp queries
/// where the adapter has them.
pub(super) fn headless() -> Result<(wgpu::Device, wgpu::Queue)> {
    let adapter = |backends| {
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        descriptor.backends = backends;
        pollster::block_on(wgpu::Instance::new(descriptor).request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
    };
    let adapter = match wgpu::Backends::from_env() {
        Some(backends) => adapter(backends),
        None => adapter(wgpu::Backends::PRIMARY).or_else(|_| adapter(wgpu::Backends::GL)),
    }
    .map_err(GpuError::NoAdapter)?;
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("sdfmarch"),
        required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .map_err(|e| GpuError::RequestDevice(e).into())
}

/// What a device does with the targets' formats, each tried alone in an error scope (the
/// device has no call that says so without its adapter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct TargetFormats {
    /// The counters' format: [`COUNTS_FORMAT`], or [`WIDE_COUNTS_FORMAT`] where the device
    /// has no write-only storage textures of the first (OpenGL).
    pub counts: wgpu::TextureFormat,
    /// Whether the targets' planes can be attachments, as the fragment pass draws them:
    /// OpenGL renders to no `R32Float` texture.
    pub attachments: bool,
}

impl TargetFormats {
    /// Tries the formats on `device`.
    pub fn of(device: &wgpu::Device) -> TargetFormats {
        let counts = if has_storage(device, COUNTS_FORMAT) { COUNTS_FORMAT } else { WIDE_COUNTS_FORMAT };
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
        TargetFormats { counts, attachments }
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
/// stage, and write-only storage textures of the target formats (the counters' in one of
/// its two), each tried alone, so that the error names the one missing; and the formats
/// the targets take there.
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
    let targets = [(COLOR_FORMAT, "colour target"), (DEPTH_FORMAT, "depth target"), (SURFACE_FORMAT, "surface plane")];
    for (format, what) in targets {
        if !has_storage(device, format) {
            return Err(
                GpuError::Unsupported(format!("write-only storage textures of {format:?}, for the {what}")).into()
            );
        }
    }
    let formats = TargetFormats::of(device);
    if formats.counts == WIDE_COUNTS_FORMAT && !has_storage(device, WIDE_COUNTS_FORMAT) {
        let what =
            format!("write-only storage textures of {COUNTS_FORMAT:?} or {WIDE_COUNTS_FORMAT:?}, for the counters");
        return Err(GpuError::Unsupported(what).into());
    }
    Ok(formats)
}

/// Waits for an error scope and returns its error, if any.
pub(super) fn block_on_scope(scope: wgpu::ErrorScopeGuard) -> Result<()> {
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(GpuError::Wgpu(e).into()),
        None => Ok(()),
    }
}

/// Maps the first `len` bytes of `buffer` (a `MAP_READ` buffer), waits, and copies them.
pub(super) fn map_read(device: &wgpu::Device, buffer: &wgpu::Buffer, len: u64) -> Result<Vec<u8>> {
    let (send, recv) = std::sync::mpsc::channel();
    // On a lost device the buffer is invalid, and mapping it is an error, not a panic.
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    buffer.slice(..len).map_async(wgpu::MapMode::Read, move |r| {
        let _ = send.send(r);
    });
    block_on_scope(scope)?;
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(GpuError::Poll)?;
    recv.recv().unwrap_or(Err(wgpu::BufferAsyncError)).map_err(GpuError::Map)?;
    let bytes = buffer.slice(..len).get_mapped_range().map_err(GpuError::MapRange)?.to_vec();
    buffer.unmap();
    Ok(bytes)
}

/// The storage textures the compute kernel binds: colour, depth, counters and surface.
const TARGETS: u32 = 4;

/// The bindings of a kernel for `pass`: the tape (0), the configuration (1) and the tile
/// lists (5), and for the compute pass the colour, depth, counter and surface targets as
/// storage textures (2 to 4, and 6), which the fragment pass writes (all but the surface)
/// as attachments instead.
pub(super) fn bind_group_layout(
    device: &wgpu::Device,
    pass: Pass,
    counts: wgpu::TextureFormat,
) -> wgpu::BindGroupLayout {
    let entries = layout_entries(pass, counts);
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("sdfmarch"), entries: &entries })
}

/// The entries of [`bind_group_layout`], which `backend_tests.rs` turns into the binding
/// maps of wgpu's Metal, DirectX 12 and OpenGL back ends.
pub(super) fn layout_entries(pass: Pass, counts: wgpu::TextureFormat) -> Vec<wgpu::BindGroupLayoutEntry> {
    let visibility = match pass {
        Pass::Compute => wgpu::ShaderStages::COMPUTE,
        Pass::Fragment => wgpu::ShaderStages::FRAGMENT,
    };
    let entry = |binding, ty| wgpu::BindGroupLayoutEntry { binding, visibility, ty, count: None };
    let storage = wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Storage { read_only: true },
        has_dynamic_offset: false,
        min_binding_size: None,
    };
    let storage_texture = |format| wgpu::BindingType::StorageTexture {
        access: wgpu::StorageTextureAccess::WriteOnly,
        format,
        view_dimension: wgpu::TextureViewDimension::D2,
    };
    let config = wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Storage { read_only: true },
        has_dynamic_offset: false,
        min_binding_size: wgpu::BufferSize::new(size_of::<GpuConfig>() as u64),
    };
    let mut entries = vec![entry(0, storage), entry(1, config), entry(5, storage)];
    if pass == Pass::Compute {
        entries.extend([
            entry(2, storage_texture(COLOR_FORMAT)),
            entry(3, storage_texture(DEPTH_FORMAT)),
            entry(4, storage_texture(counts)),
            entry(6, storage_texture(SURFACE_FORMAT)),
        ]);
    }
    entries
}
