// The tape interpreter: a translation of `src/cpu/eval.rs`. It depends on no entry
// point: any stage that binds `tape` can call it. STACK_SIZE is the scene's maximum
// stack depth, prepended by the assembler.

// The compiled scene (layout in `src/compile/pack.rs`).
@group(0) @binding(0) var<storage, read> tape: array<vec4<u32>>;

// The point `p` in a primitive's local frame, and the factor back to world distance.
fn to_local(p: vec3f, t: u32) -> vec4f {
    if (t == NO_TRANSFORM) {
        return vec4f(p, 1.0);
    }
    let hp = vec4f(p, 1.0);
    let q = vec3f(dot(param(t), hp), dot(param(t + 1u), hp), dot(param(t + 2u), hp));
    return vec4f(q, param(t + 3u).x);
}

fn leaf_distance(ins: vec4<u32>, p: vec3f) -> f32 {
    let q = to_local(p, ins.z);
    return primitive_distance(ins.x & 0xffu, q.xyz, ins.y) * q.w;
}

// Instructions the interpreter loop runs per iteration: 1, 4 or 16. The renderer raises
// it on CPU adapters: llvmpipe, the software driver CI uses, ends every loop of an
// invocation once their iterations add up to 65535, which a long tape reaches within a
// pixel. Elsewhere it stays 1, and the driver drops the unrolled copies.
override UNROLL: u32 = 1u;

// Tape instructions run by this invocation, for the statistics.
var<private> node_evals: u32;

// Whether prune instruction `ins` fires at `p` over the value `top` on the stack (see
// `Prune` in tape.rs): the operand's bounding sphere proves the blend equals `top`.
fn prune_fires(ins: vec4<u32>, p: vec3f, top: f32) -> bool {
    let sphere = param(ins.y);
    let rest = param(ins.y + 1u);
    let outside = length(p - sphere.xyz) - sphere.w;
    return outside > 0.0 && outside * rest.x > rest.z * top + rest.y;
}

// Whether prune instruction `ins` runs: only with culling on, as in `eval_culled`.
fn prune_runs(ins: vec4<u32>) -> bool {
    return HAS_PRUNES && (ins.x & 0xffu) == OP_PRUNE && frame.counts.y != 0u;
}

// Executes the instruction at `*pc` on the distance stack of `sp` entries and advances
// `*pc`; returns the new `sp`. Past `end` it does nothing.
fn exec_distance(pc: ptr<function, u32>, end: u32, p: vec3f, stack: ptr<function, array<f32, STACK_SIZE>>, sp: u32) -> u32 {
    if (*pc >= end) {
        return sp;
    }
    let ins = tape[HEADER_WORDS + *pc];
    *pc += 1u;
    let op = ins.x & 0xffu;
    if (op < OP_UNION) {
        node_evals++;
        (*stack)[sp] = leaf_distance(ins, p);
        return sp + 1u;
    }
    if (HAS_PRUNES && op == OP_PRUNE) {
        if (prune_runs(ins)) {
            node_evals++;
            if (prune_fires(ins, p, (*stack)[sp - 1u])) {
                *pc += ins.z;
            }
        }
        return sp;
    }
    node_evals++;
    let top = (*stack)[sp - 1u];
    let second = (*stack)[sp - 2u];
    let swapped = (ins.x & SWAPPED_BIT) != 0u;
    let a = select(second, top, swapped);
    let b = select(top, second, swapped);
    (*stack)[sp - 2u] = blend(op, (ins.x >> 16u) & 0xffu, param(ins.y).x, a, b).x;
    return sp - 1u;
}

// Four `exec_distance` calls, for the unrolled loop.
fn exec_distance4(pc: ptr<function, u32>, end: u32, p: vec3f, stack: ptr<function, array<f32, STACK_SIZE>>, sp: u32) -> u32 {
    var s = exec_distance(pc, end, p, stack, sp);
    s = exec_distance(pc, end, p, stack, s);
    s = exec_distance(pc, end, p, stack, s);
    return exec_distance(pc, end, p, stack, s);
}

// The distance computed by instructions `start..end`.
fn eval_range(start: u32, end: u32, p: vec3f) -> f32 {
    var stack: array<f32, STACK_SIZE>;
    var sp = 0u;
    var pc = start;
    loop {
        // Calls, not a loop: llvmpipe counts the iterations of every loop.
        if (UNROLL >= 16u && pc + 16u <= end) {
            sp = exec_distance4(&pc, end, p, &stack, sp);
            sp = exec_distance4(&pc, end, p, &stack, sp);
            sp = exec_distance4(&pc, end, p, &stack, sp);
            sp = exec_distance4(&pc, end, p, &stack, sp);
            continue;
        }
        if (UNROLL >= 4u && pc + 4u <= end) {
            sp = exec_distance4(&pc, end, p, &stack, sp);
            continue;
        }
        if (pc >= end) {
            break;
        }
        sp = exec_distance(&pc, end, p, &stack, sp);
    }
    return stack[0];
}

// Per-tile object lists (layout in `src/compile/tiles.rs`), and the list this
// invocation evaluates: `list_count` objects from word `list_start`, or every object
// when `list_count` is 0. The tracer sets it for primary rays only.
@group(0) @binding(5) var<storage, read> tiles: array<u32>;
var<private> list_start: u32;
var<private> list_count: u32;

// Makes `count` objects from word `start` the current list (0: every object), and tells
// a generated kernel which objects' code to run.
fn set_list(start: u32, count: u32) {
    list_start = start;
    list_count = count;
    if (GENERATED) {
        generated_list();
    }
}

// The object at position `k` of the current list.
fn listed_object(k: u32) -> u32 {
    if (list_count == 0u) {
        return k;
    }
    return tiles[list_start + k];
}

// Whether object `o`, at position `k`, can be skipped at `p` because its bounds prove it
// no nearer than the minimum `best` of position `best_k` (ties go to the lower
// position): then the minimum is the same without it (see `eval_objects` in eval.rs).
fn object_skippable(o: u32, k: u32, p: vec3f, best: f32, best_k: u32) -> bool {
    let base = tape[2].x + 2u * o;
    let sphere = bitcast<vec4f>(tape[base + 1u]);
    let outside = length(p - sphere.xyz) - sphere.w;
    let lb = outside * bitcast<f32>(tape[base].z);
    return sphere.w >= 0.0 && outside > 0.0 && (lb > best || (lb == best && k > best_k));
}

// The instruction range of object `o`, or for the interpreters the whole tape as one
// object when culling is off; and the number of objects to visit. The generated kernel
// has code per object only: without culling it visits every object, skipping none.
fn object_range(o: u32) -> vec2<u32> {
    if (!GENERATED && frame.counts.y == 0u) {
        return vec2<u32>(0u, tape[0].x);
    }
    return tape[tape[2].x + 2u * o].xy;
}

fn object_count() -> u32 {
    if (frame.counts.y == 0u) {
        return select(1u, tape[2].y, GENERATED);
    }
    return select(tape[2].y, list_count, list_count != 0u);
}

// The position in the list that won the last evaluation along this ray; the tracer
// resets it per pixel. Visiting it first lowers the minimum early, so more objects are
// skipped.
var<private> hint: u32;

// The position visited `k`-th: the hint, then the others in order.
fn object_index(k: u32) -> u32 {
    if (k == 0u) {
        return hint;
    }
    return select(k, k - 1u, k <= hint);
}

// Whether a value `d` at position `i` replaces the minimum `best` of position `best_i`.
fn improves(k: u32, d: f32, i: u32, best: f32, best_i: u32) -> bool {
    return k == 0u || d < best || (d == best && i < best_i);
}

// The signed distance at `p`: the inner loop of sphere tracing. With culling on, the
// minimum over the objects of the current list, skipping those that cannot be nearer.
// `object_distance` is the interpreter over the object's instructions or, in a
// generated kernel, the value of the straight-line code made for it, which
// `generated_all` runs for every object first (both assembled by `src/gpu/shader.rs`).
fn eval_distance(p: vec3f) -> f32 {
    if (GENERATED) {
        generated_all(p);
    }
    var best = 0.0;
    var best_i = 0u;
    let count = object_count();
    for (var k = 0u; k < count; k++) {
        let i = object_index(k);
        let o = listed_object(i);
        if (k > 0u && frame.counts.y != 0u && object_skippable(o, i, p, best, best_i)) {
            continue;
        }
        let d = object_distance(o, p);
        if (improves(k, d, i, best, best_i)) {
            best = d;
            best_i = i;
        }
    }
    if (GENERATED && frame.counts.y == 0u) {
        // The union chain over the objects, as the unculled tape counts it.
        node_evals += count - 1u;
    }
    hint = best_i;
    return best;
}

// A distance with its surface material.
struct Sample {
    dist: f32,
    albedo: vec3f,
    roughness: f32,
    metalness: f32,
    material: u32,
}

// The stacks of the material evaluation.
struct SampleStack {
    dist: array<f32, STACK_SIZE>,
    albedo_rough: array<vec4f, STACK_SIZE>,
    metal_weight: array<vec2f, STACK_SIZE>,
    material: array<u32, STACK_SIZE>,
}

// `exec_distance` with materials: executes the instruction at `*pc` on `st`'s stacks of
// `sp` entries and advances `*pc`; returns the new `sp`. Past `end` it does nothing.
fn exec_sample(pc: ptr<function, u32>, end: u32, p: vec3f, st: ptr<function, SampleStack>, sp_in: u32) -> u32 {
    if (*pc >= end) {
        return sp_in;
    }
    let ins = tape[HEADER_WORDS + *pc];
    *pc += 1u;
    let op = ins.x & 0xffu;
    if (HAS_PRUNES && op == OP_PRUNE) {
        if (prune_runs(ins) && prune_fires(ins, p, (*st).dist[sp_in - 1u])) {
            *pc += ins.z;
        }
        return sp_in;
    }
    if (op < OP_UNION) {
        (*st).dist[sp_in] = leaf_distance(ins, p);
        (*st).albedo_rough[sp_in] = param(ins.w);
        (*st).metal_weight[sp_in] = vec2f(param(ins.w + 1u).x, 1.0);
        (*st).material[sp_in] = (ins.w - tape[0].w) / 2u;
        return sp_in + 1u;
    }
    let sp = sp_in - 1u;
    let swapped = (ins.x & SWAPPED_BIT) != 0u;
    let ia = select(sp - 1u, sp, swapped);
    let ib = select(sp, sp - 1u, swapped);
    let r = blend(op, (ins.x >> 16u) & 0xffu, param(ins.y).x, (*st).dist[ia], (*st).dist[ib]);
    let w = r.y;
    let wa = (*st).metal_weight[ia].y * w;
    let wb = (*st).metal_weight[ib].y * (1.0 - w);
    (*st).dist[sp - 1u] = r.x;
    // `a w + b (1 - w)` is exact at w = 0 and w = 1, as a hard blend needs.
    (*st).albedo_rough[sp - 1u] = (*st).albedo_rough[ia] * w + (*st).albedo_rough[ib] * (1.0 - w);
    let metal = (*st).metal_weight[ia].x * w + (*st).metal_weight[ib].x * (1.0 - w);
    (*st).metal_weight[sp - 1u] = vec2f(metal, max(max(wa, wb), 1e-30));
    (*st).material[sp - 1u] = select((*st).material[ib], (*st).material[ia], wa >= wb);
    return sp;
}

// Four `exec_sample` calls, for the unrolled loop.
fn exec_sample4(pc: ptr<function, u32>, end: u32, p: vec3f, st: ptr<function, SampleStack>, sp: u32) -> u32 {
    var s = exec_sample(pc, end, p, st, sp);
    s = exec_sample(pc, end, p, st, s);
    s = exec_sample(pc, end, p, st, s);
    return exec_sample(pc, end, p, st, s);
}

// The distance and material computed by instructions `start..end`, unrolled like
// `eval_range` where the renderer asks.
fn eval_sample_range(start: u32, end: u32, p: vec3f) -> Sample {
    var st: SampleStack;
    var sp = 0u;
    var pc = start;
    loop {
        if (UNROLL >= 16u && pc + 16u <= end) {
            sp = exec_sample4(&pc, end, p, &st, sp);
            sp = exec_sample4(&pc, end, p, &st, sp);
            sp = exec_sample4(&pc, end, p, &st, sp);
            sp = exec_sample4(&pc, end, p, &st, sp);
            continue;
        }
        if (UNROLL >= 4u && pc + 4u <= end) {
            sp = exec_sample4(&pc, end, p, &st, sp);
            continue;
        }
        if (pc >= end) {
            break;
        }
        sp = exec_sample(&pc, end, p, &st, sp);
    }
    return Sample(st.dist[0], st.albedo_rough[0].xyz, st.albedo_rough[0].w, st.metal_weight[0].x, st.material[0]);
}

// The distance and material at `p` over the objects: run once per hit, not per step.
// Kernels for scenes of one material call it not at all (`eval_sample` in the prelude).
fn eval_sample_objects(p: vec3f) -> Sample {
    var best: Sample;
    var best_o = 0u;
    let count = object_count();
    for (var k = 0u; k < count; k++) {
        let o = object_index(k);
        if (k > 0u && frame.counts.y != 0u && object_skippable(o, o, p, best.dist, best_o)) {
            continue;
        }
        let range = object_range(o);
        let s = eval_sample_range(range.x, range.y, p);
        if (improves(k, s.dist, o, best.dist, best_o)) {
            best = s;
            best_o = o;
        }
    }
    hint = best_o;
    return best;
}
