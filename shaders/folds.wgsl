// Cells shared by a repeat's copies, or a mirror's: a translation of `Tape::fold_at`
// (`src/compile/folds.rs`) and of `fold_code` (`src/cpu/objects.rs`). A point looks its
// cell up folded into its own copy, in the tree of its copy's class, or into the image
// on the positive side of each mirrored axis.

// The code of object `o` at `p`, whose copies share their cells through the fold at word
// `f` (`GpuFold`): the leaf of its class's tree that holds `p` folded into its own copy;
// outside that tree's cube, the object's instructions with the bound from the box of
// every copy (none inside it), as a ball of no offset.
fn fold_code(o: u32, f: u32, p: vec3f) -> ObjectCode {
    let head = tape.words[f];
    let step = head.x;
    let hp = vec4f(p, 1.0);
    let x = vec3f(dot(param(step), hp), dot(param(step + 1u), hp), dot(param(step + 2u), hp));
    let spacing = param(f + FOLD_SPACING_WORD);
    let half = param(f + FOLD_HALF_WORD).xyz;
    let reach = param(f + FOLD_REACH_WORD).xyz;
    let repeats = ((vec3<u32>(head.y) >> vec3<u32>(0u, 1u, 2u)) & vec3<u32>(1u)) != vec3<u32>(0u);
    let mirrors = ((vec3<u32>(head.y) >> vec3<u32>(3u, 4u, 5u)) & vec3<u32>(1u)) != vec3<u32>(0u);
    let last = half + half;
    // The own copy, and the point in its frame.
    let own = own_copy(x, param(f + FOLD_CENTRE_WORD).xyz, spacing.xyz, half);
    let q = select(select(x, abs(x), mirrors), x - spacing.xyz * (own - half), repeats);
    // The sign that takes a folded vector back to the point's side of each mirror.
    let sign = select(vec3f(1.0), select(vec3f(-1.0), vec3f(1.0), x >= vec3f(0.0)), mirrors);
    // Its class: the interior, each of the `reach + 1` copies at either end, or every copy
    // where there is no interior (`FoldAxis::class_of`).
    let lo = reach + 1.0;
    let hi = last - lo;
    let ends = select(select(lo, lo + 1.0 + (own - hi - 1.0), own > hi), own, own < lo);
    let every = last + 1.0 <= reach + reach + 3.0;
    let kind = vec3<u32>(select(vec3f(0.0), select(ends, own, every), repeats));
    let t = f + FOLD_WORDS + FOLD_TREE_WORDS * (kind.x + head.z * (kind.y + head.w * kind.z));
    let cube = param(t);
    let rest = tape.words[t + 1u];
    let u = (q - cube.xyz) * bitcast<f32>(rest.y);
    let range = object_range(o);
    if (any(abs(u) > vec3f(1.0))) {
        let gap = max(max(param(f + FOLD_GRID_LO_WORD).xyz - x, x - param(f + FOLD_GRID_HI_WORD).xyz), vec3f(0.0));
        // A point in the box that rounding put past its cube's face has no bound.
        let outside = sqrt(gap.x * gap.x + gap.y * gap.y + gap.z * gap.z);
        let b = select(CELL_NO_BOUND, outside * spacing.w * object_inv_stretch(o), outside > 0.0);
        return ObjectCode(range, b, b, vec3f(0.0), copy_clip(o, f, x, repeats));
    }
    let leaf = leaf_at(rest.x, u);
    // The offset from the leaf's centre, a vector of the modifier's frame, in the world.
    let e = (u - leaf.centre) * cube.w * sign;
    let world = (param(step).xyz * e.x + param(step + 1u).xyz * e.y + param(step + 2u).xyz * e.z) * (spacing.w * spacing.w);
    var code = leaf_code(leaf, range, world);
    code.clear = copy_clip(o, f, x, repeats);
    return code;
}

// The index of the copy (`0..=2 half` an axis) that `x`, a point of the modifier's frame,
// is in, told apart about the child's `centre`, as `unfold_repeat` finds it
// (`FoldAxis::own`).
fn own_copy(x: vec3f, centre: vec3f, spacing: vec3f, half: vec3f) -> vec3f {
    return clamp(floor((x - centre) / spacing + half + 0.5), vec3f(0.0), half + half);
}

// The reach of a primary ray's step from `x_at`, the point in the modifier's frame of
// the fold at word `f` of object `o`: outside the box of every copy, where the pixel
// cone is under 1, to where the ray enters it grown by the tolerance, and on from there
// (or from `x_at` inside it, or anywhere past that cone) to where the ray leaves the
// own copy's cell, or meets that copy's bounding sphere grown by the tolerance,
// whichever comes first; NO_FLOOR where the ray misses the grown box, and CELL_NO_BOUND
// where the fold does not clip, the object's bounds are stretched (a bound
// primitive's), the stage is off or the step is not a primary ray's (over every object:
// a shadow ray's, whose march reads no reach), and in that sphere (`copy_clip` and
// `copies_reach` in src/cpu/clip.rs).
fn copy_clip(o: u32, f: u32, x_at: vec3f, repeats: vec3<bool>) -> f32 {
    let spacing = param(f + FOLD_SPACING_WORD);
    let scale = spacing.w;
    let clear = param(f + FOLD_REACH_WORD).w * scale;
    if (list_count == 0u || clear <= bound_floor || object_inv_stretch(o) != 1.0 || !stage_on(STAGE_CLIP)) {
        return CELL_NO_BOUND;
    }
    let step = tape.words[f].x;
    let u = vec3f(dot(param(step).xyz, ray_dir), dot(param(step + 1u).xyz, ray_dir), dot(param(step + 2u).xyz, ray_dir));
    let lo = param(f + FOLD_GRID_LO_WORD).xyz;
    let hi = param(f + FOLD_GRID_HI_WORD).xyz;
    // A cone of 1 or more: no grown box bounds where the ray comes near.
    let outside = ray_cone < 1.0 && (any(x_at < lo) || any(x_at > hi));
    var entry = 0.0;
    if (outside) {
        let far = length(x_at - (lo + hi) * 0.5) + length(hi - lo) * 0.5;
        let grow = vec3f((bound_floor / scale + ray_cone * far) / (1.0 - ray_cone));
        entry = box_entry(x_at, u, lo - grow, hi + grow);
        if (entry < 0.0) {
            return NO_FLOOR;
        }
    }
    let x = x_at + u * entry;
    let floor_in = bound_floor + ray_cone * entry;
    if (clear <= floor_in) {
        return entry * (1.0 + ray_cone) + bound_floor;
    }
    let sphere = param(f + FOLD_CENTRE_WORD);
    let half = param(f + FOLD_HALF_WORD).xyz;
    let last = half + half;
    let own = own_copy(x, sphere.xyz, spacing.xyz, half);
    // The ray within the cell, and where the tolerance stays under `clear`.
    var exit = select(NO_FLOOR, (clear - floor_in) / ray_cone, ray_cone > 0.0);
    let w = select(x - sphere.xyz, x - spacing.xyz * (own - half) - sphere.xyz, repeats);
    let wall = 0.5 * spacing.xyz;
    let up = repeats & (u > vec3f(0.0)) & (own < last);
    let down = repeats & (u < vec3f(0.0)) & (own > vec3f(0.0));
    let along = select(vec3f(1.0), u, up | down);
    let to_wall = select(select(vec3f(NO_FLOOR), (-wall - w) / along, down), (wall - w) / along, up);
    exit = max(min(exit, min(to_wall.x, min(to_wall.y, to_wall.z))), 0.0);
    let r = sphere.w + (floor_in + ray_cone * exit) / scale;
    let a = dot(u, u);
    let b = dot(w, u);
    let c = dot(w, w) - r * r;
    if (c <= 0.0) {
        return select(CELL_NO_BOUND, entry * (1.0 + ray_cone) + bound_floor, outside);
    }
    let disc = b * b - a * c;
    if (b < 0.0 && disc >= 0.0) {
        exit = min(exit, (-b - sqrt(disc)) / a);
    }
    return (entry + exit) * (1.0 + ray_cone) + bound_floor;
}

// How far along `u` (per world unit of the ray) from `x` the ray enters the box
// `lo..=hi`, or 0 inside it; -1 where it misses it (`box_entry` in src/cpu/clip.rs).
fn box_entry(x: vec3f, u: vec3f, lo: vec3f, hi: vec3f) -> f32 {
    let flat = u == vec3f(0.0);
    if (any(flat & ((x < lo) | (x > hi)))) {
        return -1.0;
    }
    let along = select(u, vec3f(1.0), flat);
    let a = (lo - x) / along;
    let b = (hi - x) / along;
    let n = select(min(a, b), vec3f(0.0), flat);
    let z = select(max(a, b), vec3f(NO_FLOOR), flat);
    let near = max(0.0, max(n.x, max(n.y, n.z)));
    let far = min(NO_FLOOR, min(z.x, min(z.y, z.z)));
    return select(-1.0, near, near <= far);
}
