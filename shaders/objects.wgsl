// The scene's value as the minimum over its objects, skipping each object whose bounds
// prove it no nearer than the minimum so far: a translation of `src/cpu/objects.rs`.
// The caller says which culling stages run (`set_stages`) and which objects to visit
// (`set_list`); nothing here reads the tracer's configuration.

// The culling stages that run, a STAGE_* bit each; 0 for none, the unculled evaluation.
var<private> stages: u32;

fn set_stages(bits: u32) {
    stages = bits;
}

// Whether any stage runs: the culled evaluation, object by object.
fn culling() -> bool {
    return stages != 0u;
}

fn stage_on(bit: u32) -> bool {
    return (stages & bit) != 0u;
}

// Per-tile object lists (`TileLists` in `src/compile/tiles.rs`, with the layout of
// `GpuTileHeader`): per tile, row-major, the first word of its list and its length, then
// the lists' object indices, then per block, row-major, the span its primary rays run
// over (`Spans` in `src/compile/beams.rs`), two `f32` as bits. Word indices count from
// `words[0]`.
struct TileBuffer {
    tiles_x: u32,
    tile_size: u32,
    ranges_base: u32,
    objects_base: u32,
    blocks_x: u32,
    block_size: u32,
    spans_base: u32,
    words: array<u32>,
}

@group(0) @binding(BINDING_TILES) var<storage, read> tiles: TileBuffer;

// The list of the tile of pixel `px`: its first word and its length.
fn tile_list(px: vec2<u32>) -> vec2<u32> {
    let at = tiles.ranges_base + 2u * ((px.y / tiles.tile_size) * tiles.tiles_x + px.x / tiles.tile_size);
    return vec2<u32>(tiles.objects_base + tiles.words[at], tiles.words[at + 1u]);
}

// Where the primary ray of pixel `px` starts and ends: its block's span.
fn block_span(px: vec2<u32>) -> vec2f {
    let at = tiles.spans_base + 2u * ((px.y / tiles.block_size) * tiles.blocks_x + px.x / tiles.block_size);
    return bitcast<vec2f>(vec2<u32>(tiles.words[at], tiles.words[at + 1u]));
}

// The list this invocation evaluates: `list_count` objects from word `list_start`, or
// every object when `list_count` is 0. The tracer sets it for primary rays only.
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
    return tiles.words[list_start + k];
}

// A lower bound of object `o`'s value at `p` from its bounding sphere, or -inf inside it
// (`Bounds::lower_bound`).
fn object_lower_bound(o: u32, p: vec3f) -> f32 {
    let sphere = object_sphere(o);
    let outside = length(p - sphere.xyz) - sphere.w;
    return select(CELL_NO_BOUND, outside * object_inv_stretch(o), sphere.w >= 0.0 && outside > 0.0);
}

// Whether an object of lower bound `lb`, at position `k`, can be skipped because that
// proves it no nearer than the minimum `best` of position `best_k` (ties go to the lower
// position): then the minimum is the same without it (see `eval_objects` in objects.rs).
fn object_skippable(lb: f32, k: u32, best: f32, best_k: u32) -> bool {
    return lb > best || (lb == best && k > best_k);
}

// The instruction range of object `o`, or for the interpreters the whole tape as one
// object when culling is off; and the number of objects to visit. The generated kernel
// has code per object only: without culling it visits every object, skipping none.
fn object_range(o: u32) -> vec2<u32> {
    if (!GENERATED && !culling()) {
        return vec2<u32>(0u, tape.header.instr_count);
    }
    return object_instructions(o);
}

// The floor (`eval_reach` and `eval_staged` in objects.rs): where an object's cell bound
// at the point is above it, the bound stands for the object's value. The tracer sets it
// to the hit tolerance for the steps of a march, where it holds over a tile's list only
// (set it after `set_list`), as on the CPU, whose primary evaluation over every object
// has none; to a shadow ray's clearance for its steps (`set_shadow_floor`); and to
// NO_FLOOR for everything else.
const NO_FLOOR: f32 = 3.4028235e38;
var<private> bound_floor: f32;
fn set_floor(f: f32) {
    bound_floor = select(NO_FLOOR, f, list_count != 0u);
}
fn set_shadow_floor(f: f32) {
    bound_floor = f;
}

// The primary ray's unit direction and pixel cone, which a step's reach needs
// (`eval_reach` in objects.rs); the tracer sets them per march.
var<private> ray_dir: vec3f;
var<private> ray_cone: f32;
fn set_ray(dir: vec3f, cone: f32) {
    ray_dir = dir;
    ray_cone = cone;
}

// The reach of the last `eval_distance`'s step, as a distance: its value, or beyond it
// where a cell bound stood for an object's value.
var<private> step_reach: f32;

// The reach of a step from inside a cell whose bound is `value` at its centre and `at_p`
// at the point, `e` being the point less the centre: to the far side of the ball about
// the centre over which the object stays above the tolerance (`ball_reach` in
// objects.rs).
fn ball_reach(value: f32, at_p: f32, e: vec3f) -> f32 {
    let rho = (value - bound_floor) / (1.0 + 2.0 * ray_cone);
    let b = dot(e, ray_dir);
    let c = dot(e, e) - rho * rho;
    if (c >= 0.0) {
        return at_p;
    }
    let exit = sqrt(b * b - c) - b;
    return max(exit * (1.0 + ray_cone) + bound_floor, at_p);
}

// The instructions that evaluate an object at a point, and a lower bound of its value
// there (`CELL_NO_BOUND` where there is none).
struct ObjectCode {
    range: vec2<u32>,
    bound: f32,
    // The cell's bound at its centre, and the point less that centre, in world units.
    centre_bound: f32,
    offset: vec3f,
    // The reach of a primary ray's step through a fold's copies (`copy_clip`), or
    // CELL_NO_BOUND.
    clear: f32,
}
const CELL_NO_BOUND: f32 = -3.4028235e38;

// Those of object `o` at `p`: the pruned instructions of the leaf cell that holds `p`,
// with the cell's bound at `p`, where the object has cells and `p` is inside their cube,
// or through its fold where its copies share their cells (`fold_code`); else
// `object_range` (see `object_code` in objects.rs).
fn object_code(o: u32, p: vec3f) -> ObjectCode {
    let range = ObjectCode(object_range(o), CELL_NO_BOUND, CELL_NO_BOUND, vec3f(0.0), CELL_NO_BOUND);
    if (!stage_on(STAGE_REGIONS)) {
        return range;
    }
    if (HAS_FOLDS && object_fold(o) != NO_FOLD) {
        return fold_code(o, object_fold(o), p);
    }
    let root = object_cells(o);
    if (root == NO_CELLS) {
        return range;
    }
    let sphere = object_sphere(o);
    let u = (p - sphere.xyz) * object_inv_radius(o);
    if (any(abs(u) > vec3f(1.0))) {
        return range;
    }
    let leaf = leaf_at(root, u);
    let e = (u - leaf.centre) * sphere.w;
    return leaf_code(leaf, range.range, e);
}

// A leaf cell and its centre in its cube's units.
struct Leaf {
    cell: Cell,
    centre: vec3f,
}

// The leaf of the cell tree at word `root` that holds `u`, a point of its cube in the
// cube's units: the descent reads `u`'s cell at the deepest level, as integer
// coordinates, a bit per level from the top (`Tape::leaf_of`).
fn leaf_at(root: u32, u: vec3f) -> Leaf {
    let cells = f32(1u << CELL_DEPTH);
    let at = min(vec3<u32>((u + 1.0) * 0.5 * cells), vec3<u32>((1u << CELL_DEPTH) - 1u));
    var node = root;
    var level = 0u;
    var c = cell(node);
    // The compile builds no tree deeper than CELL_DEPTH.
    for (; level < CELL_DEPTH && c.range.y == CELL_SPLIT; level++) {
        let b = (at >> vec3<u32>(CELL_DEPTH - 1u - level)) & vec3<u32>(1u);
        node = c.range.x + b.x + 2u * b.y + 4u * b.z;
        c = cell(node);
    }
    let centre = (vec3f(at >> vec3<u32>(CELL_DEPTH - level)) + 0.5) / f32(1u << level) * 2.0 - 1.0;
    return Leaf(c, centre);
}

// The code of `leaf`, or the object's `range` where it has none of its own, with its
// bound at the point `e` from its centre, in world units.
fn leaf_code(leaf: Leaf, range: vec2<u32>, e: vec3f) -> ObjectCode {
    let own = select(leaf.cell.range, range, leaf.cell.range.x == leaf.cell.range.y);
    return ObjectCode(own, leaf.cell.bound - sqrt(e.x * e.x + e.y * e.y + e.z * e.z), leaf.cell.bound, e, CELL_NO_BOUND);
}

fn object_count() -> u32 {
    if (!culling()) {
        return select(1u, tape.header.object_count, GENERATED);
    }
    return select(tape.header.object_count, list_count, list_count != 0u);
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

// Whether an evaluation over every object walks the objects' hierarchy (`Bvh::used`):
// with object culling, past 64 objects, in an interpreting kernel (a generated one has run every
// object's code already). Kernels for tapes without a hierarchy compile no walk.
fn walks_hierarchy() -> bool {
    return HAS_HIERARCHY && stage_on(STAGE_OBJECTS) && list_count == 0u && !GENERATED && tape.header.bvh_base != NO_BVH;
}

const WALK_END: u32 = 0xffffffffu;

// A lower bound of every object's value under node `n` at `p` (`Bounds::lower_bound`).
fn node_lower_bound(n: BvhNode, p: vec3f) -> f32 {
    let outside = length(p - n.sphere.xyz) - n.sphere.w;
    return select(CELL_NO_BOUND, outside * n.inv_stretch, outside > 0.0);
}

// The next object of the walk that the minimum `best` so far does not rule out, or
// WALK_END.
fn walk_next(w: ptr<function, Visit>, p: vec3f, best: f32) -> u32 {
    var o = WALK_END;
    loop {
        if ((*w).next < (*w).end) {
            o = bvh_object((*w).next);
            (*w).next += 1u;
            break;
        }
        if ((*w).len == 0u) {
            break;
        }
        (*w).len -= 1u;
        let n = bvh_node(walk_stack[(*w).len]);
        if (node_lower_bound(n, p) > best) {
            continue;
        }
        if (n.count > 0u) {
            (*w).next = n.first;
            (*w).end = n.first + n.count;
            continue;
        }
        // The nearer child goes on top: it lowers the minimum sooner.
        let a = n.first;
        let b = n.first + BVH_NODE_WORDS;
        let b_nearer = node_lower_bound(bvh_node(b), p) < node_lower_bound(bvh_node(a), p);
        walk_stack[(*w).len] = select(b, a, b_nearer);
        walk_stack[(*w).len + 1u] = select(a, b, b_nearer);
        (*w).len += 2u;
    }
    return o;
}

// The objects an evaluation visits, as positions in the current list: the hint first,
// then the others in order, or, where it walks the objects' hierarchy (`eval_hierarchy`
// in objects.rs), the unbounded objects and then the hierarchy depth first, the nearer
// child first, each node skipped whose sphere is no nearer than the minimum so far. `k`
// counts the visits so far; the walk's stack (`walk_stack`) holds `len` node words, and
// `next..end` are the order list's entries still to visit, a leaf's or the unbounded
// objects'. Each evaluation runs its object code at one place, inside one loop over
// `visit_next`: llvmpipe inlines every call, and a second call site of the interpreter
// doubles the kernel it compiles.
struct Visit {
    k: u32,
    first: u32,
    walking: bool,
    len: u32,
    next: u32,
    end: u32,
}

// The walk's stack, one per invocation rather than per evaluation: a walk does not
// nest, and a primary ray's evaluations over its tile's list, which never walk, do not
// clear it.
var<private> walk_stack: array<u32, MAX_BVH_DEPTH>;

fn visit_start() -> Visit {
    var v: Visit;
    v.k = 0u;
    v.first = hint;
    v.walking = walks_hierarchy();
    if (v.walking) {
        walk_stack[0] = tape.header.bvh_base;
    }
    v.len = 1u;
    v.next = tape.header.unbounded_start;
    v.end = tape.header.unbounded_start + tape.header.unbounded_count;
    return v;
}

// The next position to visit, or WALK_END.
fn visit_next(v: ptr<function, Visit>, p: vec3f, best: f32) -> u32 {
    let k = (*v).k;
    (*v).k = k + 1u;
    if (k == 0u) {
        return select(WALK_END, (*v).first, object_count() > 0u);
    }
    if (!(*v).walking) {
        return select(WALK_END, object_index(k), k < object_count());
    }
    var i = walk_next(v, p, best);
    if (i == (*v).first) {
        i = walk_next(v, p, best);
    }
    return i;
}

// The signed distance at `p`: the inner loop of sphere tracing. With culling on, the
// minimum over the objects of the current list, skipping, with object culling, those
// that cannot be nearer.
// `object_distance` is the interpreter over the object's instructions or, in a
// generated kernel, the value of the straight-line code made for it, which
// `generated_all` runs for every object first (both assembled by `src/gpu/shader.rs`).
fn eval_distance(p: vec3f) -> f32 {
    if (GENERATED) {
        generated_all(p);
    }
    var best = 0.0;
    var best_i = 0u;
    step_reach = NO_FLOOR;
    var visit = visit_start();
    loop {
        let i = visit_next(&visit, p, best);
        if (i == WALK_END) {
            break;
        }
        let o = listed_object(i);
        if (visit.k > 1u && stage_on(STAGE_OBJECTS)) {
            let lb = object_lower_bound(o, p);
            if (object_skippable(lb, i, best, best_i)) {
                step_reach = min(step_reach, lb);
                continue;
            }
            // Over every object (a shadow ray's), bounds above the floor stand for the
            // object's value, as in `eval_staged`.
            if (list_count == 0u && lb > bound_floor) {
                if (improves(visit.k - 1u, lb, i, best, best_i)) {
                    best = lb;
                    best_i = i;
                }
                continue;
            }
        }
        let rival = select(NO_FLOOR, best, visit.k > 1u && stage_on(STAGE_OBJECTS));
        let value = object_distance(o, p, rival);
        let d = value.x;
        step_reach = min(step_reach, value.y);
        if (improves(visit.k - 1u, d, i, best, best_i)) {
            best = d;
            best_i = i;
        }
    }
    if (GENERATED && !culling()) {
        // The union chain over the objects, as the unculled tape counts it.
        node_evals += object_count() - 1u;
    }
    hint = best_i;
    return best;
}

// The distance and material at `p` over every object: run once per hit, not per step.
// Kernels for scenes of one material call it not at all (`eval_sample` is assembled per
// kernel).
fn eval_sample_objects(p: vec3f) -> Sample {
    var best: Sample;
    var best_o = 0u;
    var visit = visit_start();
    loop {
        let o = visit_next(&visit, p, best.dist);
        if (o == WALK_END) {
            break;
        }
        let later = visit.k > 1u && stage_on(STAGE_OBJECTS);
        if (later && object_skippable(object_lower_bound(o, p), o, best.dist, best_o)) {
            continue;
        }
        // Where its cell's bound is above the minimum so far, it cannot lower it.
        let code = object_code(o, p);
        if (later && code.bound > best.dist) {
            continue;
        }
        let s = eval_sample_range(code.range.x, code.range.y, p);
        if (improves(visit.k - 1u, s.dist, o, best.dist, best_o)) {
            best = s;
            best_o = o;
        }
    }
    hint = best_o;
    return best;
}
