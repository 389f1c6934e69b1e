//! Every kernel variant reaches Metal, DirectX 12 and OpenGL: naga translates it to MSL,
//! HLSL and GLSL with the versions, options and binding maps that wgpu's own back ends give
//! naga, so that a kernel one of them refuses fails `cargo test`, not a user's first
//! pipeline there. Nothing runs: no Metal, DirectX 12 or native compiler is involved.

use glam::Vec3;
use wgpu::naga::back::{self, glsl, hlsl, msl};
use wgpu::naga::proc::{BoundsCheckPolicies, BoundsCheckPolicy};
use wgpu::naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};
use wgpu::naga::{Module, ResourceBinding, ShaderStage};

use super::bindings::layout_entries;
use super::kernel::{KernelKey, KernelKind, Pass};
use super::renderer::Renderer;
use super::shader::Kernel;
use crate::compile::Tape;
use crate::scene::{Blend, BlendOp, Material, PrimitiveKind, Scene, SmoothKernel, Transform};

/// The Metal Shading Language versions: 1.2, which wgpu picks on the oldest systems Rust
/// builds for (macOS 10.12, iOS 10), and 4.0, its newest.
const MSL_VERSIONS: [(u8, u8); 2] = [(1, 2), (4, 0)];

/// The shader models: 5.1, which wgpu's DirectX 12 back end uses with FXC (where it finds
/// no DXC), and 6.0, the least it asks of DXC.
const SHADER_MODELS: [hlsl::ShaderModel; 2] = [hlsl::ShaderModel::V5_1, hlsl::ShaderModel::V6_0];

/// The GLSL versions with compute shaders, which wgpu's OpenGL back end needs for any
/// kernel: OpenGL ES 3.1 and OpenGL 4.3.
const GLSL_VERSIONS: [glsl::Version; 2] =
    [glsl::Version::Embedded { version: 310, is_webgl: false }, glsl::Version::Desktop(430)];

/// The back ends a kernel is translated for, one version each.
#[derive(Clone, Copy, Debug)]
enum Target {
    Msl((u8, u8)),
    Hlsl(hlsl::ShaderModel),
    Glsl(glsl::Version),
}

/// The targets every kernel is translated for.
fn targets() -> Vec<Target> {
    MSL_VERSIONS
        .map(Target::Msl)
        .into_iter()
        .chain(SHADER_MODELS.map(Target::Hlsl))
        .chain(GLSL_VERSIONS.map(Target::Glsl))
        .collect()
}

/// The entry points a pipeline of `key` is built from (`Pipelines::get`), with the
/// pipeline constants it passes.
fn stages(key: &KernelKey) -> Vec<(ShaderStage, &'static str, back::PipelineConstants)> {
    match key.pass {
        Pass::Compute => {
            let [x, y] = Renderer::DEFAULT_WORKGROUP;
            let constants = [("WG_X".to_string(), x as f64), ("WG_Y".to_string(), y as f64)].into_iter().collect();
            vec![(ShaderStage::Compute, "main", constants)]
        }
        Pass::Fragment => vec![
            (ShaderStage::Vertex, "vertex_main", Default::default()),
            (ShaderStage::Fragment, "fragment_main", Default::default()),
        ],
    }
}

/// The layout's entries that `stage` sees, in binding order, as wgpu-core hands them to
/// its back ends.
fn visible_entries(key: &KernelKey, stage: ShaderStage) -> Vec<wgpu::BindGroupLayoutEntry> {
    let bit = match stage {
        ShaderStage::Vertex => wgpu::ShaderStages::VERTEX,
        ShaderStage::Fragment => wgpu::ShaderStages::FRAGMENT,
        _ => wgpu::ShaderStages::COMPUTE,
    };
    let mut entries: Vec<_> = layout_entries(key.pass).into_iter().filter(|e| e.visibility.contains(bit)).collect();
    entries.sort_by_key(|e| e.binding);
    entries
}

fn binding(entry: &wgpu::BindGroupLayoutEntry) -> ResourceBinding {
    ResourceBinding { group: 0, binding: entry.binding }
}

/// MSL as `wgpu-hal/src/metal/device.rs` writes it: slots counted per kind in each stage,
/// a sizes buffer after the buffers where a stage sees a storage buffer (and in a vertex
/// stage), every binding required, bounds checks restricted.
fn to_msl(
    module: &Module,
    info: &ModuleInfo,
    key: &KernelKey,
    stage: ShaderStage,
    entry: &str,
    version: (u8, u8),
) -> Result<(String, String), String> {
    let mut resources = msl::BindingMap::default();
    let (mut buffers, mut textures, mut sized) = (0, 0, stage == ShaderStage::Vertex);
    for e in visible_entries(key, stage) {
        let mut target = msl::BindTarget::default();
        match e.ty {
            wgpu::BindingType::Buffer { ty, .. } => {
                target.buffer = Some(buffers);
                buffers += 1;
                if let wgpu::BufferBindingType::Storage { read_only } = ty {
                    target.mutable = !read_only;
                    sized = true;
                }
            }
            wgpu::BindingType::StorageTexture { access, .. } => {
                target.texture = Some(textures);
                textures += 1;
                target.mutable = access != wgpu::StorageTextureAccess::ReadOnly;
            }
            other => panic!("the kernels' layouts hold no {other:?}"),
        }
        resources.insert(binding(&e), target);
    }
    let resources =
        msl::EntryPointResources { resources, immediates_buffer: None, sizes_buffer: sized.then_some(buffers) };
    let restrict = BoundsCheckPolicy::Restrict;
    let options = msl::Options {
        lang_version: version,
        per_entry_point_map: [(entry.to_string(), resources)].into_iter().collect(),
        fake_missing_bindings: false,
        bounds_check_policies: BoundsCheckPolicies {
            index: restrict,
            buffer: restrict,
            image_load: restrict,
            binding_array: BoundsCheckPolicy::Unchecked,
        },
        // The rest as wgpu's checked runtime checks and zeroed workgroup memory leave it.
        ..Default::default()
    };
    let pipeline = msl::PipelineOptions {
        entry_point: Some((stage, entry.to_string())),
        allow_and_force_point_size: false,
        vertex_pulling_transform: true,
        vertex_buffer_mappings: Vec::new(),
        binding_array_length_map: Default::default(),
    };
    let (source, translated) = msl::write_string(module, info, &options, &pipeline).map_err(|e| format!("{e:?}"))?;
    let name = translated.entry_point_names.into_iter().next().ok_or("no entry point written")?;
    Ok((source, name.map_err(|e| format!("{e:?}"))?))
}

/// HLSL as `wgpu-hal/src/dx12/device.rs` writes it: read-only storage buffers as SRVs and
/// storage textures as UAVs, each kind counted from register 0 of space 0, the special
/// constants (first vertex and instance, workgroup count) in the first free CBV, every
/// binding required, indexing restricted; a vertex stage trimmed to what its fragment
/// stage reads.
fn to_hlsl(
    module: &Module,
    info: &ModuleInfo,
    fragment: Option<&hlsl::FragmentEntryPoint<'_>>,
    key: &KernelKey,
    stage: ShaderStage,
    entry: &str,
    model: hlsl::ShaderModel,
) -> Result<(String, String), String> {
    let mut binding_map = hlsl::BindingMap::default();
    let (mut srv, mut uav) = (0, 0);
    for e in visible_entries(key, stage) {
        let register = match e.ty {
            wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: true }, .. } => &mut srv,
            wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: false }, .. }
            | wgpu::BindingType::StorageTexture { .. } => &mut uav,
            other => panic!("the kernels' layouts hold no {other:?}"),
        };
        binding_map.insert(binding(&e), hlsl::BindTarget { register: *register, ..Default::default() });
        *register += 1;
    }
    let options = hlsl::Options {
        shader_model: model,
        binding_map,
        fake_missing_bindings: false,
        special_constants_binding: Some(hlsl::BindTarget::default()),
        // The rest as wgpu's checked runtime checks leave it: indexing restricted, loops
        // bounded, workgroup memory zeroed.
        ..Default::default()
    };
    let pipeline = hlsl::PipelineOptions { entry_point: Some((stage, entry.to_string())) };
    let mut source = String::new();
    let reflection = hlsl::Writer::new(&mut source, &options, &pipeline)
        .write(module, info, fragment)
        .map_err(|e| format!("{e:?}"))?;
    let name = reflection.entry_point_names.into_iter().next().ok_or("no entry point written")?;
    Ok((source, name.map_err(|e| format!("{e:?}"))?))
}

/// GLSL as `wgpu-hal/src/gles/device.rs` writes it: one entry point, buffers and images
/// numbered per kind, the coordinate space adjusted, image bounds checks on OpenGL 4.3
/// and none on OpenGL ES.
fn to_glsl(
    module: &Module,
    info: &ModuleInfo,
    key: &KernelKey,
    stage: ShaderStage,
    entry: &str,
    version: glsl::Version,
) -> Result<(String, String), String> {
    let mut binding_map = glsl::BindingMap::default();
    let (mut buffers, mut images) = (0, 0);
    for e in visible_entries(key, stage) {
        let slot = match e.ty {
            wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { .. }, .. } => &mut buffers,
            wgpu::BindingType::StorageTexture { .. } => &mut images,
            other => panic!("the kernels' layouts hold no {other:?}"),
        };
        binding_map.insert(binding(&e), *slot);
        *slot += 1;
    }
    let options = glsl::Options {
        version,
        writer_flags: glsl::WriterFlags::ADJUST_COORDINATE_SPACE | glsl::WriterFlags::FORCE_POINT_SIZE,
        binding_map,
        zero_initialize_workgroup_memory: true,
    };
    let pipeline = glsl::PipelineOptions { shader_stage: stage, entry_point: entry.to_string(), multiview: None };
    let image_load = if matches!(version, glsl::Version::Desktop(v) if v >= 430) {
        BoundsCheckPolicy::ReadZeroSkipWrite
    } else {
        BoundsCheckPolicy::Unchecked
    };
    let policies = BoundsCheckPolicies {
        index: BoundsCheckPolicy::Unchecked,
        buffer: BoundsCheckPolicy::Unchecked,
        image_load,
        binding_array: BoundsCheckPolicy::Unchecked,
    };
    let mut source = String::new();
    glsl::Writer::new(&mut source, module, info, &options, &pipeline, policies)
        .and_then(|mut w| w.write())
        .map_err(|e| format!("{e:?}"))?;
    Ok((source, "main".to_string()))
}

/// The module of `key` as the pipelines build it, validated as wgpu-core validates it on
/// a device with no optional features and no downlevel flags: the least any back end
/// gives.
fn module(key: KernelKey, tape: &Tape) -> Result<(Module, ModuleInfo), String> {
    let module = Kernel::assemble_for(key, tape).and_then(|k| k.specialised_module()).map_err(|e| e.to_string())?;
    let info = Validator::new(ValidationFlags::all(), Capabilities::empty())
        .validate(&module)
        .map_err(|e| format!("without optional capabilities: {e:?}"))?;
    Ok((module, info))
}

/// Translates the kernel of `key` for each of its stages and targets, and returns what
/// failed, each with the variant and target named.
fn translate(kind: KernelKind, key: KernelKey, tape: &Tape) -> Vec<String> {
    let variant = format!(
        "{} stack {} unroll {} materials {} shading {} surface {} hierarchy {} indexed code {} {}",
        kind.name(),
        key.stack_size,
        key.unroll,
        key.materials,
        key.shading,
        key.surface,
        key.hierarchy,
        key.indexed_code,
        key.pass.name(),
    );
    let (module, info) = match module(key, tape) {
        Ok(m) => m,
        Err(e) => return vec![format!("{variant}: {e}")],
    };
    // HLSL trims the vertex stage's outputs to what the fragment stage reads, as wgpu does.
    let fragment = hlsl::FragmentEntryPoint::new(&module, "fragment_main");
    let mut failures = Vec::new();
    for (stage, entry, constants) in stages(&key) {
        let processed = back::pipeline_constants::process_overrides(&module, &info, Some((stage, entry)), &constants);
        let (module, info) = match processed {
            Ok(m) => m,
            Err(e) => {
                failures.push(format!("{variant}, {entry}: pipeline constants: {e:?}"));
                continue;
            }
        };
        for target in targets() {
            let written = match target {
                Target::Msl(version) => to_msl(&module, &info, &key, stage, entry, version),
                Target::Hlsl(model) => {
                    let fragment = fragment.as_ref().filter(|_| stage == ShaderStage::Vertex);
                    to_hlsl(&module, &info, fragment, &key, stage, entry, model)
                }
                Target::Glsl(version) => to_glsl(&module, &info, &key, stage, entry, version),
            };
            match written {
                Ok((source, name)) if !name.is_empty() && source.contains(&name) => {}
                Ok((_, name)) => {
                    failures.push(format!("{variant}, {entry} to {target:?}: no entry point `{name}` written"))
                }
                Err(e) => failures.push(format!("{variant}, {entry} to {target:?}: {e}")),
            }
        }
    }
    failures
}

/// The variants of `base` that the renderer builds: shaded, with and without the surface
/// plane; depth only, without the hierarchy's walk (primary
/// rays over tile lists) and with it (without tile lists); the fragment pass of each; and
/// a depth-only one that reads leaf codes of instruction indices.
fn variants(base: KernelKey) -> Vec<KernelKey> {
    let shaded = KernelKey { shading: true, ..base };
    let depth = KernelKey { shading: false, surface: false, ..base };
    let mut keys = Vec::new();
    for surface in [false, true] {
        keys.push(KernelKey { surface, pass: Pass::Compute, ..shaded });
    }
    keys.extend([
        KernelKey { pass: Pass::Fragment, ..shaded },
        KernelKey { hierarchy: false, pass: Pass::Compute, ..depth },
        KernelKey { pass: Pass::Compute, ..depth },
        KernelKey { pass: Pass::Fragment, ..depth },
        KernelKey { indexed_code: true, pass: Pass::Compute, ..depth },
    ]);
    keys
}

/// Translates every variant of each base key, and fails with every failure listed.
fn check(kind: KernelKind, bases: &[(KernelKey, &Tape)]) {
    let failures: Vec<String> = bases
        .iter()
        .flat_map(|&(base, tape)| variants(base).into_iter().flat_map(move |key| translate(kind, key, tape)))
        .collect();
    assert!(failures.is_empty(), "{} translations failed:\n{}", failures.len(), failures.join("\n"));
}

/// A sphere and a box moved aside in a smooth union, of `materials` materials (1 or 2).
fn blob(materials: usize) -> Tape {
    let mut scene = Scene::new();
    let ms: Vec<_> = (0..materials)
        .map(|i| scene.add_material(Material::new(Vec3::new(0.8, 0.3 + 0.4 * i as f32, 0.2))).unwrap())
        .collect();
    let a = scene.add_primitive(PrimitiveKind::Sphere.example(), ms[0]).unwrap();
    let b = scene.add_primitive(PrimitiveKind::Box.example(), ms[materials - 1]).unwrap();
    scene.set_transform(b, Transform::from_translation(Vec3::new(0.5, 0.2, 0.0))).unwrap();
    let u = scene.add_blend(Blend::smooth_union(0.2), a, b).unwrap();
    scene.add_root(u).unwrap();
    Tape::compile(&scene).unwrap()
}

/// Every primitive, joined in pairs by every hard blend and every smooth blend with every
/// smooth kernel, of three materials: a root per pair, as an object of three primitives
/// or more would get cells, and a tape with cells no generated kernel.
fn everything() -> Tape {
    let mut scene = Scene::new();
    let ms: Vec<_> =
        (0..3).map(|i| scene.add_material(Material::new(Vec3::new(0.2 * i as f32, 0.5, 0.7))).unwrap()).collect();
    let hard =
        [BlendOp::Union, BlendOp::Intersection, BlendOp::Subtraction, BlendOp::Xor].map(|op| Blend::new(op, 0.0));
    let smooth = [BlendOp::SmoothUnion, BlendOp::SmoothIntersection, BlendOp::SmoothSubtraction]
        .into_iter()
        .flat_map(|op| SmoothKernel::ALL.iter().map(move |&kernel| Blend::new(op, 0.2).with_kernel(kernel)));
    let blends: Vec<Blend> = hard.into_iter().chain(smooth).collect();
    assert!(2 * blends.len() >= PrimitiveKind::ALL.len());
    let mut kinds = PrimitiveKind::ALL.iter().cycle().enumerate();
    for (j, blend) in blends.into_iter().enumerate() {
        let pair = [(); 2].map(|_| {
            let (i, &kind) = kinds.next().unwrap();
            let p = scene.add_primitive(kind.example(), ms[i % ms.len()]).unwrap();
            let at = Vec3::new(3.0 * j as f32, 0.4 * (i % 2) as f32, 0.0);
            scene.set_transform(p, Transform::from_translation(at)).unwrap();
            p
        });
        let root = scene.add_blend(blend, pair[0], pair[1]).unwrap();
        scene.add_root(root).unwrap();
    }
    Tape::compile(&scene).unwrap()
}

/// The generic kernel, at each unroll and at small, middling and large stacks.
#[test]
fn generic_kernels_translate() {
    let tape = blob(1);
    let bases: Vec<_> = [(1, 1), (7, 4), (64, 16)]
        .into_iter()
        .map(|(stack, unroll)| (KernelKey::generic(stack, unroll), &tape))
        .collect();
    check(KernelKind::Generic, &bases);
}

/// Specialised kernels: of several materials and of one (the one-material evaluation),
/// plain and unrolled.
#[test]
fn specialised_kernels_translate() {
    let (two, one) = (blob(2), blob(1));
    let key = |tape: &Tape, unroll| KernelKey::for_tape(tape, KernelKind::Specialised, unroll).unwrap();
    let (a, b) = (key(&two, 1), key(&one, 16));
    assert!(a.materials && !b.materials);
    check(KernelKind::Specialised, &[(a, &two), (b, &one)]);
}

/// The generated kernel of a tape holding every primitive, blend and smooth kernel.
#[test]
fn generated_kernels_translate() {
    let tape = everything();
    let key = KernelKey::for_tape(&tape, KernelKind::Generated, 4).unwrap();
    assert!(key.is_generated(), "the tape of {} instructions falls back to the specialised kernel", tape.len());
    let all = KernelKey::generic(1, 1);
    assert_eq!((key.primitives, key.blends), (all.primitives, all.blends), "the tape leaves out an opcode");
    check(KernelKind::Generated, &[(key, &tape)]);
}

/// The layouts and the default workgroup fit wgpu's downlevel limits, which its OpenGL ES
/// 3.1 and DirectX 11-class adapters guarantee and every other adapter passes.
#[test]
fn layouts_fit_the_downlevel_limits() {
    let limits = wgpu::Limits::downlevel_defaults();
    for pass in [Pass::Compute, Pass::Fragment] {
        let entries = layout_entries(pass);
        let count = |f: fn(&wgpu::BindingType) -> bool| entries.iter().filter(|e| f(&e.ty)).count() as u32;
        let buffers =
            count(|t| matches!(t, wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { .. }, .. }));
        let textures = count(|t| matches!(t, wgpu::BindingType::StorageTexture { .. }));
        assert!(buffers <= limits.max_storage_buffers_per_shader_stage, "{pass:?}: {buffers} storage buffers");
        assert!(textures <= limits.max_storage_textures_per_shader_stage, "{pass:?}: {textures} storage textures");
        assert!(entries.len() as u32 <= limits.max_bindings_per_bind_group);
    }
    let [x, y] = Renderer::DEFAULT_WORKGROUP;
    assert!(x <= limits.max_compute_workgroup_size_x && y <= limits.max_compute_workgroup_size_y);
    assert!(x * y <= limits.max_compute_invocations_per_workgroup);
}
