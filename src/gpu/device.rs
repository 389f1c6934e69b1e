//! The device around the renderer: a headless one where the caller has none, error
//! scopes turned into `Result`s, and buffer reads.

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
