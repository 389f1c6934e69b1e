//! Every WGSL distance function, blend kernel, modifier and point move against its Rust
//! twin in f64, one function at a time, so that a drift in a hand translation names the
//! function rather than a differing image.
//!
//! A small compute kernel, appended to the generic kernel's assembled source, calls the
//! generated dispatch (`primitive_distance`, and so each `sd_<name>`; `blend`, and so each
//! `blend_<name>`; `modify`, and so each `modify_<name>`; `unfold_step`, and so each
//! `unfold_<name>`) on a jittered grid of points, and writes what it returns. Each value
//! (each component of a moved point) is held to `cpu::primitive`, `cpu::blend`,
//! `cpu::modifier` or `cpu::unfold` in f64 at the same f32 inputs.
//!
//! The bound is the f32 rounding of the same formula: the Rust reference run in f32 at
//! the same inputs (`cpu::primitive::<f32>`) errs by `e32` against f64, and the GPU may err
//! by `4 e32 + 16 eps32 s`, `s` the size of the inputs (`1 + |p| +` the largest
//! parameter). Rounding does that; a wrong sign, constant or branch does not.

use crate::common;

use common::Rng;
use common::gpu::shared;
use common::scenes::primitive_cases;
use sdfmarch::compile::{Opcode, primitive_params};
use sdfmarch::cpu::{DomainOp, V3, blend, modifier, primitive, unfold, v3};
use sdfmarch::gpu::{Kernel, KernelKey, Renderer};
use sdfmarch::naga;
use sdfmarch::scene::{BlendOp, ModifierKind, PrimitiveKind, SmoothKernel};
use wgpu::util::DeviceExt;

/// A case's op at or past this is a point move's code plus it.
const DOMAIN_CASE: u32 = 256;

/// The conformance kernel: case `i` evaluates one function at one point.
const ENTRY: &str = "
const DOMAIN_CASE: u32 = 256u;

struct FunctionCase {
    op: u32,
    // A primitive's or a modifier's parameter word, or a smooth blend's kernel.
    word: u32,
    // A blend's k, or a modifier's operand.
    k: f32,
    pad: u32,
    // A primitive's point, a blend's operands in x and y, or a warp's point in its frame.
    p: vec4f,
}

@group(1) @binding(0) var<storage, read> function_cases: array<FunctionCase>;
@group(1) @binding(1) var<storage, read_write> function_values: array<vec4f>;

@compute @workgroup_size(64)
fn conformance(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i >= arrayLength(&function_values)) {
        return;
    }
    let c = function_cases[i];
    if (c.op < OP_UNION) {
        function_values[i] = vec4f(primitive_distance(c.op, c.p.xyz, c.word), 0.0, 0.0, 0.0);
    } else if (c.op >= DOMAIN_CASE) {
        function_values[i] = vec4f(unfold_step(c.op - DOMAIN_CASE, c.p.xyz, c.word), 0.0);
    } else if (c.op >= OP_MODIFIERS) {
        function_values[i] = vec4f(modify(c.op, c.k, c.word, vec4f(c.p.xyz, 1.0)), 0.0, 0.0, 0.0);
    } else {
        function_values[i] = vec4f(blend(c.op, c.word, c.k, c.p.x, c.p.y), 0.0, 0.0);
    }
}
";

/// One evaluation: the function, its inputs, the lane of its output held to the
/// reference (a moved point's component), and its f64 reference value and weight.
struct Case {
    name: String,
    gpu: [u32; 8],
    lane: usize,
    reference: [f64; 2],
    /// The f32 reference's error against f64, and the size of the inputs.
    e32: f64,
    size: f64,
}

/// The jittered grid of `n`³ points in the cube of half-size `half`.
fn grid(n: usize, half: f64, rng: &mut Rng) -> Vec<[f32; 3]> {
    let step = 2.0 * half / n as f64;
    let at = |i: usize, rng: &mut Rng| (-half + step * (i as f64 + 0.5 + 0.4 * (rng.unit() - 0.5))) as f32;
    let mut out = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                out.push([at(i, rng), at(j, rng), at(k, rng)]);
            }
        }
    }
    out
}

fn v<T: sdfmarch::cpu::Real>(p: [f32; 3]) -> V3<T> {
    v3(T::of(p[0] as f64), T::of(p[1] as f64), T::of(p[2] as f64))
}

/// Every primitive case at every grid point, with its parameters appended to `words`.
fn primitive_cases_at(words: &mut Vec<f32>, rng: &mut Rng) -> Vec<Case> {
    let mut out = Vec::new();
    for &kind in PrimitiveKind::ALL {
        for shape in primitive_cases(kind) {
            let params = primitive_params(&shape);
            let word = (words.len() / 4) as u32;
            words.extend(params.iter().map(|&x| x as f32));
            let largest = params.iter().fold(0f64, |m, x| m.max(x.abs()));
            let (_, radius) = shape.local_bounds();
            let half = if radius.is_finite() { 1.3 * radius.max(0.5) } else { 2.0 };
            for p in grid(9, half, rng) {
                let d64 = primitive::<f64>(kind, v(p), &params);
                let d32 = primitive::<f32>(kind, v(p), &params) as f64;
                let code = Opcode::Primitive(kind).code();
                let bits = [code, word, 0, 0, p[0].to_bits(), p[1].to_bits(), p[2].to_bits(), 0];
                let size = 1.0 + v::<f64>(p).length() + largest;
                out.push(Case {
                    name: format!("sd_{} {shape:?}", kind.name()),
                    gpu: bits,
                    lane: 0,
                    reference: [d64, 0.0],
                    e32: (d32 - d64).abs(),
                    size,
                });
            }
        }
    }
    out
}

/// Every blend, with every kernel and blend radius, at every pair of operands on a grid.
fn blend_cases(rng: &mut Rng) -> Vec<Case> {
    let mut out = Vec::new();
    for &op in BlendOp::ALL {
        let kernels: &[SmoothKernel] = if op.is_smooth() { SmoothKernel::ALL } else { &[SmoothKernel::Quadratic] };
        for &kernel in kernels {
            for k in [0.0f32, 0.02, 0.3] {
                for p in grid(24, 1.0, rng).into_iter().step_by(24) {
                    let (a, b) = (p[0], p[1]);
                    let (d64, w64) = blend::<f64>(op, kernel, k as f64, a as f64, b as f64);
                    let (d32, _) = blend::<f32>(op, kernel, k, a, b);
                    let code = Opcode::Blend(op).code();
                    let bits =
                        [code, sdfmarch::compile::kernel_code(kernel), k.to_bits(), 0, a.to_bits(), b.to_bits(), 0, 0];
                    let size = 1.0 + (a.abs() + b.abs() + k) as f64;
                    let name = format!("blend_{} {} k={k}", op.name(), kernel.name());
                    out.push(Case {
                        name,
                        gpu: bits,
                        lane: 0,
                        reference: [d64, w64],
                        e32: (d32 as f64 - d64).abs(),
                        size,
                    });
                }
            }
        }
    }
    out
}

/// Every modifier, with parameters from none to large, at child values on a grid from
/// inside to outside; each parameter set is words of its own in `words`. A warp's cases
/// also put the point in its frame (at the scale 1 of no transform) on a grid through
/// and past its sphere, with rates and frequencies from none to large.
fn modifier_cases(words: &mut Vec<f32>, rng: &mut Rng) -> Vec<Case> {
    let mut out = Vec::new();
    for &kind in ModifierKind::ALL.iter().filter(|k| k.is_instruction()) {
        let sets: Vec<[f32; 8]> = match kind {
            ModifierKind::Round | ModifierKind::Onion => {
                [0.0f32, 0.02, 0.3, 1e3].iter().map(|&c| [c, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).collect()
            }
            ModifierKind::Displace => [(0.0, 0.0), (0.05, 12.0), (0.3, 2.5), (1e-3, 300.0)]
                .iter()
                .map(|&(a, f): &(f32, f32)| [a, f, 1.0 / (1.0 + a * f), a, 0.1, -0.2, 0.3, 0.9])
                .collect(),
            _ => [0.0f32, 1.5, 7.0, 300.0].iter().map(|&k| [k, 0.0, 0.0, 0.0, 0.0, 0.2, 0.0, 1.1]).collect(),
        };
        for q in sets {
            let word = (words.len() / 4) as u32;
            words.extend(q);
            let q64 = q.map(|x| x as f64);
            let warp = kind.is_warp();
            let (points, every) = if warp { (grid(5, 1.5, rng), 24 * 24 * 4) } else { (vec![[0.0; 3]], 24) };
            for p in points {
                for d in grid(24, 1.5, rng).into_iter().step_by(every).map(|g| g[0]) {
                    let d64 = modifier::<f64>(kind, d as f64, &q64, || (v(p), 1.0));
                    let d32 = modifier::<f32>(kind, d, &q64, || (v(p), 1.0));
                    let at = p.map(f32::to_bits);
                    let bits = [Opcode::Modifier(kind).code(), word, d.to_bits(), 0, at[0], at[1], at[2], 0];
                    let size =
                        1.0 + d.abs() as f64 + v::<f64>(p).length() + q64.iter().fold(0f64, |m, x| m.max(x.abs()));
                    let name = format!("modify_{} {q:?}", kind.name());
                    out.push(Case {
                        name,
                        gpu: bits,
                        lane: 0,
                        reference: [d64, 0.0],
                        e32: (d32 as f64 - d64).abs(),
                        size,
                    });
                }
            }
        }
    }
    out
}

/// Every point move, with parameters of each kind of copy (a repeat's candidates
/// towards and away from the point's side, at the grid's ends and past them, and without
/// end; a polar
/// repeat's of two and six copies), at every point of a grid through and past the
/// copies; each component of the moved point is a case, and each parameter set words of
/// its own in `words`.
fn domain_cases(words: &mut Vec<f32>, rng: &mut Rng) -> Vec<Case> {
    let sector = |n: f64| std::f64::consts::TAU / n;
    let rep = |words: [[f64; 3]; 5]| words.iter().flat_map(|w| [w[0], w[1], w[2], 0.0]).collect::<Vec<f64>>();
    let rep = |s, h, d, m, c| rep([s, h, d, m, c]);
    let params: Vec<(DomainOp, Vec<f64>)> = vec![
        // Signs, then the axes mirrored (the point's own side taken first).
        (DomainOp::Reflect, vec![-1.0, 1.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
        (DomainOp::Reflect, vec![1.0, -1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0]),
        (DomainOp::Reflect, vec![1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0]),
        // Spacing, half the count less one, the candidate, the window's reach and the
        // child's centre: windows that turn at the grid's ends, and that hold more copies
        // than the grid.
        (DomainOp::Repeat, rep([0.7, 1.0, 1.3], [1.0, 0.0, 2.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])),
        (DomainOp::Repeat, rep([0.7, 1.0, 1.3], [1.0, 0.0, 2.0], [1.0, 0.0, -1.0], [0.0, 0.0, 1.0], [0.2, 0.0, -0.4])),
        (DomainOp::Repeat, rep([0.45, 0.9, 1.0], [0.5, 1.5, 0.0], [2.0, -1.0, 0.0], [2.0, 1.0, 0.0], [-0.1, 0.3, 0.0])),
        // Without end along x and z.
        (DomainOp::Repeat, rep([0.7, 1.0, 0.4], [-1.0, 0.0, -1.0], [1.0, 0.0, -2.0], [0.0, 0.0, 2.0], [0.3, 0.0, 0.1])),
        (DomainOp::Polar, vec![6.0, sector(6.0), 0.0, 0.0]),
        (DomainOp::Polar, vec![6.0, sector(6.0), -1.0, 0.0]),
        (DomainOp::Polar, vec![2.0, sector(2.0), 1.0, 0.0]),
        (DomainOp::Elongate, vec![-0.5, 0.0, -1.2, 0.0, 0.5, 0.0, 1.2, 0.0]),
        (DomainOp::Elongate, vec![-2.5, -1.0, -0.3, 0.0, 1.5, 3.0, 0.3, 0.0]),
        (DomainOp::Turn, vec![1.5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
        (DomainOp::Turn, vec![-40.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
        (DomainOp::Turn, vec![0.7, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]),
        (DomainOp::Turn, vec![-3.0, 0.0, 0.0, 0.0, 0.6, 0.0, 0.8, 0.0, 0.0, 0.6, -0.8, 0.0]),
    ];
    let mut out = Vec::new();
    for (op, q) in params {
        let word = (words.len() / 4) as u32;
        words.extend(q.iter().map(|&x| x as f32));
        for p in grid(9, 3.0, rng) {
            let moved64 = unfold::<f64>(op, v(p), &q);
            let moved32 = unfold::<f32>(op, v(p), &q);
            let bits = [DOMAIN_CASE + op.code(), word, 0, 0, p[0].to_bits(), p[1].to_bits(), p[2].to_bits(), 0];
            let size = 1.0 + v::<f64>(p).length() + q.iter().fold(0f64, |m, x| m.max(x.abs()));
            let lanes64 = [moved64.x, moved64.y, moved64.z];
            let lanes32 = [moved32.x, moved32.y, moved32.z];
            for lane in 0..3 {
                out.push(Case {
                    name: format!("unfold_{} {q:?}", op.name()),
                    gpu: bits,
                    lane,
                    reference: [lanes64[lane], 0.0],
                    e32: (lanes32[lane] as f64 - lanes64[lane]).abs(),
                    size,
                });
            }
        }
    }
    out
}

/// Runs the conformance kernel over `cases`, with the parameter words `words`.
fn run(r: &Renderer, words: &[f32], cases: &[Case]) -> Vec<[f32; 4]> {
    let mut kernel = Kernel::assemble(KernelKey::generic(2, 1));
    kernel.source.push_str(ENTRY);
    let module = kernel.validate().expect("the conformance kernel validates");
    // The tape's body starts after its header, where the WGSL struct says.
    let header = module
        .types
        .iter()
        .find_map(|(_, t)| match (&t.name, &t.inner) {
            (Some(n), naga::TypeInner::Struct { members, .. }) if n == "TapeBuffer" => Some(members[1].offset),
            _ => None,
        })
        .expect("TapeBuffer");
    let device = r.device();
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("conformance"),
        source: wgpu::ShaderSource::Wgsl(kernel.source.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("conformance"),
        layout: None,
        module: &shader,
        entry_point: Some("conformance"),
        compilation_options: Default::default(),
        cache: None,
    });
    let mut tape = vec![0u8; header as usize];
    tape.extend_from_slice(bytemuck::cast_slice(words));
    let storage = |label, contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
    };
    let tape = storage("tape", &tape, wgpu::BufferUsages::STORAGE);
    let inputs: Vec<u32> = cases.iter().flat_map(|c| c.gpu).collect();
    let inputs = storage("cases", bytemuck::cast_slice(&inputs), wgpu::BufferUsages::STORAGE);
    let size = (cases.len() * 16) as u64;
    let outputs = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("values"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let group = |index: u32, entries: &[wgpu::BindGroupEntry]| {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(index),
            entries,
        })
    };
    let tape_group = group(0, &[wgpu::BindGroupEntry { binding: 0, resource: tape.as_entire_binding() }]);
    let io_group = group(
        1,
        &[
            wgpu::BindGroupEntry { binding: 0, resource: inputs.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: outputs.as_entire_binding() },
        ],
    );
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &tape_group, &[]);
        pass.set_bind_group(1, &io_group, &[]);
        pass.dispatch_workgroups((cases.len() as u32).div_ceil(64), 1, 1);
    }
    encoder.copy_buffer_to_buffer(&outputs, 0, &readback, 0, size);
    r.queue().submit([encoder.finish()]);
    readback.slice(..).map_async(wgpu::MapMode::Read, |result| result.expect("map"));
    device.poll(wgpu::PollType::wait_indefinitely()).expect("poll");
    let values = bytemuck::cast_slice(&readback.slice(..).get_mapped_range().unwrap()).to_vec();
    readback.unmap();
    values
}

/// Asserts each GPU value against the f64 reference, within the bound of the module
/// documentation; `weight` says whether the second lane (a blend's weight) counts too.
fn assert_conform(cases: &[Case], values: &[[f32; 4]], weight: bool) {
    for (c, got) in cases.iter().zip(values) {
        let allowed = 4.0 * c.e32 + 16.0 * f32::EPSILON as f64 * c.size;
        let err = (got[c.lane] as f64 - c.reference[0]).abs();
        assert!(
            err <= allowed,
            "{}: at {:?} the GPU gives {}, Rust in f64 {} (error {err:e}, allowed {allowed:e})",
            c.name,
            &c.gpu[4..7].iter().map(|b| f32::from_bits(*b)).collect::<Vec<_>>(),
            got[c.lane],
            c.reference[0]
        );
        if weight {
            let err = (got[1] as f64 - c.reference[1]).abs();
            assert!(err <= 1e-5, "{}: weight {} against {} in f64", c.name, got[1], c.reference[1]);
        }
    }
}

/// Every `sd_<name>`, on every parameter case of `common::scenes::primitive_cases`.
#[test]
fn primitives_match_rust() {
    conform_each(primitive_cases_at, 23, PrimitiveKind::ALL.len());
}

/// Every `modify_<name>` with parameters from none to large.
#[test]
fn modifiers_match_rust() {
    conform_each(modifier_cases, 31, ModifierKind::ALL.iter().filter(|k| k.is_instruction()).count());
}

/// Every `unfold_<name>`, each component of the point it moves.
#[test]
fn point_moves_match_rust() {
    conform_each(domain_cases, 37, DomainOp::ALL.len());
}

/// The cases `make` writes (their parameter words into its first argument), from the
/// seed, cover `kinds` functions by name, and each conforms.
fn conform_each(make: fn(&mut Vec<f32>, &mut Rng) -> Vec<Case>, seed: u64, kinds: usize) {
    let Some(r) = shared() else { return };
    let mut words = Vec::new();
    let cases = make(&mut words, &mut Rng::new(seed));
    let named: std::collections::BTreeSet<&str> = cases.iter().map(|c| c.name.split(' ').next().unwrap()).collect();
    assert_eq!(named.len(), kinds);
    assert_conform(&cases, &run(&r, &words, &cases), false);
}

/// Every `blend_<name>` with every kernel, and its weight of `a`'s material.
#[test]
fn blends_match_rust() {
    let Some(r) = shared() else { return };
    let cases = blend_cases(&mut Rng::new(29));
    // The tape binding holds one word, which no blend reads.
    assert_conform(&cases, &run(&r, &[0.0; 4], &cases), true);
}
