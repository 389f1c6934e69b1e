//! eframe's default wgpu device, with timestamp queries where the adapter has them, so that
//! `Renderer::last_gpu_ms` can report a dispatch's GPU time, and on OpenGL the adapter's
//! own limits, since eframe asks WebGL2's there, which have no storage textures (shared
//! with `examples/egui.rs`).

use std::sync::Arc;

use eframe::egui_wgpu::{WgpuSetup, WgpuSetupCreateNew};
use sdfmarch::wgpu;

/// The setup to put in `eframe::NativeOptions::wgpu_options`.
pub fn wgpu_setup() -> WgpuSetup {
    let default = WgpuSetupCreateNew::without_display_handle();
    let base = Arc::clone(&default.device_descriptor);
    WgpuSetup::CreateNew(WgpuSetupCreateNew {
        device_descriptor: Arc::new(move |adapter| {
            let mut descriptor = base(adapter);
            descriptor.required_features |= adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
            if adapter.get_info().backend == wgpu::Backend::Gl {
                descriptor.required_limits = adapter.limits();
            }
            descriptor
        }),
        ..default
    })
}
