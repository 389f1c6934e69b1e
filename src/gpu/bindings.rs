//! The kernel's bindings: one list of their numbers, which the generated prelude gives
//! the WGSL declarations (`BINDING_<NAME>`), the bind group layout every kernel shares,
//! and each dispatch's bind group.

use super::config::GpuConfig;
use super::formats::{COLOR_FORMAT, COUNTS_FORMAT, DEPTH_FORMAT, SURFACE_FORMAT};
use super::kernel::Pass;

/// A binding of group 0, numbered as its WGSL declaration is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Binding {
    /// The packed tape (`shaders/pack.wgsl`).
    Tape = 0,
    /// The frame's configuration (`shaders/config.wgsl`).
    Config = 1,
    /// The colour target (`shaders/compute.wgsl`).
    Color = 2,
    /// The depth target (`shaders/compute.wgsl`).
    Depth = 3,
    /// The counters' target (`shaders/compute.wgsl`).
    Counts = 4,
    /// The tile lists (`shaders/objects.wgsl`).
    Tiles = 5,
    /// The surface plane (`shaders/variants/store_surface.wgsl`).
    Surface = 6,
}

impl Binding {
    /// Every binding, with the name its WGSL constant carries.
    pub(crate) const ALL: [(Binding, &'static str); 7] = [
        (Binding::Tape, "TAPE"),
        (Binding::Config, "CONFIG"),
        (Binding::Color, "COLOR"),
        (Binding::Depth, "DEPTH"),
        (Binding::Counts, "COUNTS"),
        (Binding::Tiles, "TILES"),
        (Binding::Surface, "SURFACE"),
    ];

    /// The compute pass's storage textures, which the fragment pass writes (all but the
    /// surface) as attachments instead, in the order of [`RenderTargets`](super::RenderTargets)'
    /// bound textures.
    pub(crate) const TEXTURES: [Binding; 4] = [Binding::Color, Binding::Depth, Binding::Counts, Binding::Surface];

    /// Its binding number.
    pub(crate) const fn index(self) -> u32 {
        self as u32
    }
}

/// The bind group layout of a kernel for `pass`: [`layout_entries`].
pub(super) fn bind_group_layout(device: &wgpu::Device, pass: Pass) -> wgpu::BindGroupLayout {
    let entries = layout_entries(pass);
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("sdfmarch"), entries: &entries })
}

/// The bindings of a kernel for `pass`: the tape, the configuration and the tile lists,
/// and for the compute pass the [`Binding::TEXTURES`] as storage textures. `backend_tests.rs`
/// turns them into the binding maps of wgpu's Metal, DirectX 12 and OpenGL back ends.
pub(super) fn layout_entries(pass: Pass) -> Vec<wgpu::BindGroupLayoutEntry> {
    let visibility = match pass {
        Pass::Compute => wgpu::ShaderStages::COMPUTE,
        Pass::Fragment => wgpu::ShaderStages::FRAGMENT,
    };
    let entry =
        |binding: Binding, ty| wgpu::BindGroupLayoutEntry { binding: binding.index(), visibility, ty, count: None };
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
    let mut entries =
        vec![entry(Binding::Tape, storage), entry(Binding::Config, config), entry(Binding::Tiles, storage)];
    if pass == Pass::Compute {
        let formats = [COLOR_FORMAT, DEPTH_FORMAT, COUNTS_FORMAT, SURFACE_FORMAT];
        entries.extend(Binding::TEXTURES.into_iter().zip(formats).map(|(b, f)| entry(b, storage_texture(f))));
    }
    entries
}

/// The bind group of one dispatch: the tape's, the configuration's and the tile lists'
/// buffers, and for the compute pass the targets' views, in the order of
/// [`Binding::TEXTURES`].
pub(super) fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    pass: Pass,
    [tape, config, tiles]: [&wgpu::Buffer; 3],
    views: &[wgpu::TextureView; 4],
) -> wgpu::BindGroup {
    fn buffer(binding: Binding, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry { binding: binding.index(), resource: b.as_entire_binding() }
    }
    let mut entries = vec![buffer(Binding::Tape, tape), buffer(Binding::Config, config), buffer(Binding::Tiles, tiles)];
    if pass == Pass::Compute {
        for (binding, view) in Binding::TEXTURES.into_iter().zip(views) {
            entries.push(wgpu::BindGroupEntry {
                binding: binding.index(),
                resource: wgpu::BindingResource::TextureView(view),
            });
        }
    }
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("sdfmarch"), layout, entries: &entries })
}
