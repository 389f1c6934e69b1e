//! The device around the renderer: a headless one where the caller has none, error
//! scopes turned into `Result`s, buffer reads, and the bind group layout every kernel
//! shares.

use super::config::GpuConfig;
use super::formats::{COLOR_FORMAT, DEPTH_FORMAT, SURFACE_FORMAT};
use super::kernel::Pass;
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
