// The compiled scene's storage buffer: a header, then a body of 16-byte words whose
// indices every instruction holds (layout in `src/compile/pack.rs`, the Rust twin; a test
// holds `Header` to `GpuHeader`). Accessors name each lane, so no other file reads the
// buffer's words.

struct Header {
    instr_count: u32,
    params_base: u32,
    transforms_base: u32,
    materials_base: u32,
    // xyz: the scene's bounding sphere's centre; w: its radius, -1 when unbounded, -2
    // when the scene draws nothing.
    bounds: vec4f,
    objects_base: u32,
    object_count: u32,
    cells_base: u32,
    // The objects' hierarchy's first node's word, or NO_BVH; the word of its object
    // indices; where the unbounded objects' indices start among them, and how many.
    @align(16) bvh_base: u32,
    order_base: u32,
    unbounded_start: u32,
    unbounded_count: u32,
}

struct TapeBuffer {
    header: Header,
    words: array<vec4<u32>>,
}

@group(0) @binding(BINDING_TAPE) var<storage, read> tape: TapeBuffer;

// One instruction (`GpuInstr`): its code word (opcode, swapped flag, kernel), the word of
// its parameters, its operand lane and its material word.
struct Instr {
    code: u32,
    param: u32,
    operand: u32,
    material: u32,
}

// The instruction at position `i` of a code: word `i`, an object's instruction or a
// copy in a leaf's code; where the leaves' codes are indices (`INDEXED_CODE`), past
// `instr_count` the one named by entry `i - instr_count` of them, four a word
// (`compile::pack`).
fn instr(i: u32) -> Instr {
    var at = i;
    let count = tape.header.instr_count;
    if (INDEXED_CODE && i >= count) {
        // A leaf cell's code: instruction indices after the instructions, four a word.
        let k = i - count;
        at = tape.words[count + k / 4u][k % 4u];
    }
    let w = tape.words[at];
    return Instr(w.x, w.y, w.z, w.w);
}

fn instr_op(ins: Instr) -> u32 {
    return ins.code & OP_MASK;
}

// A blend's flag: operand b was evaluated first, so a is on top of the stack.
fn instr_swapped(ins: Instr) -> bool {
    return (ins.code & SWAPPED_BIT) != 0u;
}

// A smooth blend's kernel.
fn instr_kernel(ins: Instr) -> u32 {
    return (ins.code >> KERNEL_SHIFT) & OP_MASK;
}

// A primitive's or a warp's transform word, or NO_TRANSFORM.
fn instr_transform(ins: Instr) -> u32 {
    return ins.operand;
}

// A prune's skip count: the instructions of the operand and its blend.
fn instr_skip(ins: Instr) -> u32 {
    return ins.operand;
}

// Four parameters at word w.
fn param(w: u32) -> vec4f {
    return bitcast<vec4f>(tape.words[w]);
}

// A material (`GpuMaterial`) at word w.
struct Material {
    albedo: vec3f,
    roughness: f32,
    metalness: f32,
}

fn material(w: u32) -> Material {
    let a = param(w);
    return Material(a.xyz, a.w, param(w + MATERIAL_METALNESS_WORD).x);
}

// The index of the material at word w.
fn material_id(w: u32) -> u32 {
    return (w - tape.header.materials_base) / MATERIAL_WORDS;
}

// One object of the scene (`GpuObject`), OBJECT_WORDS words: its instructions start..end, the
// factor 1 / stretch of its lower bound and the word of its cell tree's root (or
// NO_CELLS); its bounding sphere (radius -1 when unbounded); 1 / radius and the word of
// its fold (or NO_FOLD). Each accessor reads one word.
fn object_instructions(o: u32) -> vec2<u32> {
    return tape.words[tape.header.objects_base + OBJECT_WORDS * o].xy;
}

fn object_inv_stretch(o: u32) -> f32 {
    return bitcast<f32>(tape.words[tape.header.objects_base + OBJECT_WORDS * o].z);
}

fn object_cells(o: u32) -> u32 {
    return tape.words[tape.header.objects_base + OBJECT_WORDS * o].w;
}

fn object_sphere(o: u32) -> vec4f {
    return bitcast<vec4f>(tape.words[tape.header.objects_base + OBJECT_WORDS * o + OBJECT_SPHERE_WORD]);
}

fn object_inv_radius(o: u32) -> f32 {
    return bitcast<f32>(tape.words[tape.header.objects_base + OBJECT_WORDS * o + OBJECT_INV_RADIUS_WORD].x);
}

// The word of object `o`'s fold (`GpuFold`), or NO_FOLD.
fn object_fold(o: u32) -> u32 {
    return tape.words[tape.header.objects_base + OBJECT_WORDS * o + OBJECT_INV_RADIUS_WORD].y;
}

// A cell at word w: a leaf's first and end instruction words and its bound; or a split
// cell's first child's word and CELL_SPLIT.
struct Cell {
    range: vec2<u32>,
    bound: f32,
}
fn cell(w: u32) -> Cell {
    let c = tape.words[w];
    return Cell(c.xy, bitcast<f32>(c.z));
}

// A node of the objects' hierarchy at word w (`GpuBvhNode`): its sphere; a split node's
// first child's word, or a leaf's first object in the order list; the leaf's object count
// (0 where split); and 1 / stretch.
struct BvhNode {
    sphere: vec4f,
    first: u32,
    count: u32,
    inv_stretch: f32,
}
fn bvh_node(w: u32) -> BvhNode {
    let n = tape.words[w + BVH_NODE_REST_WORD];
    return BvhNode(bitcast<vec4f>(tape.words[w]), n.x, n.y, bitcast<f32>(n.z));
}

// Entry k of the hierarchy's object indices.
fn bvh_object(k: u32) -> u32 {
    return tape.words[tape.header.order_base + k / 4u][k % 4u];
}

// The point p in the local frame of the transform at word t (or NO_TRANSFORM), and the
// factor back to world distance; where the transform starts a chain of steps of the
// modifiers that move points (`shaders/domains.wgsl`), after them.
fn to_local(p: vec3f, t: u32) -> vec4f {
    if (t == NO_TRANSFORM) {
        return vec4f(p, 1.0);
    }
    let scale = param(t + TRANSFORM_SCALE_WORD);
    let hp = vec4f(moved_point(p, bitcast<u32>(scale.y)), 1.0);
    let q = vec3f(dot(param(t), hp), dot(param(t + 1u), hp), dot(param(t + 2u), hp));
    return vec4f(q, scale.x);
}
