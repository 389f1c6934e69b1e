// What travels on the interpreter's stack (`StackValue` in `src/cpu/value.rs`): a bare
// distance, or a `Sample` of the distance with its material. Each value type `V` has a
// stack `V_stack`, a result `V_value`, and the stack operations that `eval.wgsl` is
// assembled with: push a leaf, read the top distance, blend the top two, modify the top,
// read the result.

// A distance: the stack of the march, the normals and the shadows.
alias distance_stack = array<f32, STACK_SIZE>;
alias distance_value = f32;

fn distance_leaf(st: ptr<function, distance_stack>, sp: u32, ins: Instr, d: f32) {
    (*st)[sp] = d;
}

fn distance_top(st: ptr<function, distance_stack>, sp: u32) -> f32 {
    return (*st)[sp - 1u];
}

// Pops the top two of the `sp` entries and pushes their blend by `ins`.
fn distance_blend(st: ptr<function, distance_stack>, sp: u32, ins: Instr) {
    let top = (*st)[sp - 1u];
    let second = (*st)[sp - 2u];
    let swapped = instr_swapped(ins);
    let a = select(second, top, swapped);
    let b = select(top, second, swapped);
    (*st)[sp - 2u] = blend(instr_op(ins), instr_kernel(ins), param(ins.param).x, a, b).x;
}

// Modifies the top of the `sp` entries by `ins`, a warp at `q`, the point in its frame.
fn distance_modify(st: ptr<function, distance_stack>, sp: u32, ins: Instr, q: vec4f) {
    (*st)[sp - 1u] = modify(instr_op(ins), (*st)[sp - 1u], ins.param, q);
}

fn distance_result(st: ptr<function, distance_stack>) -> f32 {
    return (*st)[0];
}

// A distance with its surface material: run once per hit, for the shading.
struct Sample {
    dist: f32,
    albedo: vec3f,
    roughness: f32,
    metalness: f32,
    material: u32,
}

// The stacks of the material evaluation: the weight of the dominant material rides with
// the metalness.
struct SampleStack {
    dist: array<f32, STACK_SIZE>,
    albedo_rough: array<vec4f, STACK_SIZE>,
    metal_weight: array<vec2f, STACK_SIZE>,
    material: array<u32, STACK_SIZE>,
}

alias sample_stack = SampleStack;
alias sample_value = Sample;

fn sample_leaf(st: ptr<function, sample_stack>, sp: u32, ins: Instr, d: f32) {
    let m = material(ins.material);
    (*st).dist[sp] = d;
    (*st).albedo_rough[sp] = vec4f(m.albedo, m.roughness);
    (*st).metal_weight[sp] = vec2f(m.metalness, 1.0);
    (*st).material[sp] = material_id(ins.material);
}

fn sample_top(st: ptr<function, sample_stack>, sp: u32) -> f32 {
    return (*st).dist[sp - 1u];
}

// Pops the top two of the `sp` entries and pushes their blend by `ins`, mixing the
// materials by the blend's weight.
fn sample_blend(st: ptr<function, sample_stack>, sp_in: u32, ins: Instr) {
    let sp = sp_in - 1u;
    let swapped = instr_swapped(ins);
    let ia = select(sp - 1u, sp, swapped);
    let ib = select(sp, sp - 1u, swapped);
    let r = blend(instr_op(ins), instr_kernel(ins), param(ins.param).x, (*st).dist[ia], (*st).dist[ib]);
    let w = r.y;
    let wa = (*st).metal_weight[ia].y * w;
    let wb = (*st).metal_weight[ib].y * (1.0 - w);
    (*st).dist[sp - 1u] = r.x;
    // `a w + b (1 - w)` is exact at w = 0 and w = 1, as a hard blend needs.
    (*st).albedo_rough[sp - 1u] = (*st).albedo_rough[ia] * w + (*st).albedo_rough[ib] * (1.0 - w);
    let metal = (*st).metal_weight[ia].x * w + (*st).metal_weight[ib].x * (1.0 - w);
    (*st).metal_weight[sp - 1u] = vec2f(metal, max(max(wa, wb), 1e-30));
    (*st).material[sp - 1u] = select((*st).material[ib], (*st).material[ia], wa >= wb);
}

// Modifies the top distance of the `sp` entries by `ins`, a warp at `q`, the point in
// its frame, keeping its material.
fn sample_modify(st: ptr<function, sample_stack>, sp: u32, ins: Instr, q: vec4f) {
    (*st).dist[sp - 1u] = modify(instr_op(ins), (*st).dist[sp - 1u], ins.param, q);
}

fn sample_result(st: ptr<function, sample_stack>) -> Sample {
    let ar = (*st).albedo_rough[0];
    return Sample((*st).dist[0], ar.xyz, ar.w, (*st).metal_weight[0].x, (*st).material[0]);
}
