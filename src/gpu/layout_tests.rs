//! The WGSL structs that Rust fills have the byte layout of their Rust twins: member by
//! member, the same names at the same offsets, and the same size.

use std::mem::{offset_of, size_of};

use super::config::{GpuConfig, GpuLight};
use super::kernel::KernelKey;
use super::shader::Kernel;
use crate::compile::{GpuHeader, GpuTileHeader};

/// `(name, offset)` of each named field of a Rust struct, leaving out `_pad` fields.
macro_rules! fields {
    ($ty:ty { $($field:ident),+ $(,)? }) => {
        [$((stringify!($field), offset_of!($ty, $field) as u32)),+]
            .into_iter()
            .filter(|(name, _)| !name.starts_with("_pad"))
            .map(|(name, offset)| (name.to_string(), offset))
            .collect::<Vec<_>>()
    };
}

/// `(name, offset)` of each member of the WGSL struct `name`, and its size.
fn wgsl_struct(module: &wgpu::naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    let (_, ty) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).expect("the struct exists");
    match &ty.inner {
        wgpu::naga::TypeInner::Struct { members, span } => {
            (members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset)).collect(), *span)
        }
        other => panic!("{name} is {other:?}"),
    }
}

fn module() -> wgpu::naga::Module {
    Kernel::assemble(KernelKey::generic(2, 1)).validate().expect("the generic kernel validates")
}

#[test]
fn config_matches_gpu_config() {
    let module = module();
    let (members, span) = wgsl_struct(&module, "Config");
    let rust = fields!(GpuConfig {
        eye,
        orthographic,
        forward,
        view_scale,
        right,
        aspect,
        up,
        max_distance,
        ambient,
        shadow_hardness,
        background,
        miss_depth,
        cone,
        flat,
        lattice_step,
        omega,
        tap_floor,
        stages,
        light_count,
        width,
        height,
        max_steps,
        shadow_steps,
        refine,
        ao_samples,
        ao_reach,
        origin,
        target_size,
        _pad,
        lights,
    });
    assert_eq!(members, rust);
    assert_eq!(span as usize, size_of::<GpuConfig>());
    let (members, span) = wgsl_struct(&module, "Light");
    assert_eq!(members, fields!(GpuLight { direction, shadows, color, _pad }));
    // WGSL rounds the struct up to its 16-byte alignment; the Rust twin pads explicitly.
    assert_eq!(span.div_ceil(16) * 16, size_of::<GpuLight>() as u32);
}

#[test]
fn tape_header_matches_gpu_header() {
    let module = module();
    let (members, span) = wgsl_struct(&module, "Header");
    let rust = fields!(GpuHeader {
        instr_count,
        params_base,
        transforms_base,
        materials_base,
        bounds,
        objects_base,
        object_count,
        cells_base,
        _pad,
        bvh_base,
        order_base,
        unbounded_start,
        unbounded_count,
    });
    assert_eq!(members, rust);
    assert_eq!(span as usize, size_of::<GpuHeader>());
    let (members, _) = wgsl_struct(&module, "TapeBuffer");
    assert_eq!(members, vec![("header".to_string(), 0), ("words".to_string(), size_of::<GpuHeader>() as u32)]);
}

#[test]
fn tile_header_matches_gpu_tile_header() {
    let (members, _) = wgsl_struct(&module(), "TileBuffer");
    let mut rust =
        fields!(GpuTileHeader { tiles_x, tile_size, ranges_base, objects_base, blocks_x, block_size, spans_base });
    rust.push(("words".to_string(), size_of::<GpuTileHeader>() as u32));
    assert_eq!(members, rust);
}
