//! The scene's value as the minimum over its objects, skipping each object whose bounds
//! prove it no nearer than the minimum so far. `shaders/objects.wgsl` is the WGSL twin.

use super::eval::{Code, run};
use super::value::StackValue;
use crate::compile::{Bvh, CELL_DEPTH, EXACT_LEAF_CODE, Fold, FoldAt, MAX_BVH_DEPTH, Tape};
use crate::real::{Real, V3, v3};
use crate::scene::{Bounds, Stage, Stages};

/// The same value as [`eval`](super::eval()), computed as the minimum over the tape's
/// objects, skipping each object whose bounds, or whose leaf cell's bound at the point,
/// prove it no nearer than the minimum so far, and running the tape's prunes. Object
/// `first` goes first (pass the last call's winner along a ray: it lowers the minimum
/// early, so more objects are skipped); ties go to the lower index whatever the order, as
/// in the union chain. Returns the value, the instructions it ran, and the winning object.
///
/// Over more than 64 objects it walks the tape's hierarchy of their bounding spheres,
/// nearest subtree first, and skips each subtree that cannot be nearer: the same
/// minimum, in time about logarithmic in the objects.
#[cfg(feature = "internals")]
pub fn eval_culled<T: Real, V: StackValue<T>>(
    tape: &Tape,
    p: V3<T>,
    stack: &mut Vec<V>,
    first: usize,
) -> (V, u64, usize) {
    eval_staged(tape, p, stack, first, Stages::ALL, T::INFINITY)
}

/// [`eval_culled`] with only the `stages` that skip objects, run prunes or use regions
/// (`objects`, `prunes`, `regions`). Past the first object visited, one whose bounds at
/// `p` are above `floor` takes them for its value, no instruction; where an object's cell
/// bound at `p` is above `floor` and its leaf's code is longer than [`EXACT_LEAF_CODE`],
/// that bound stands for its value, one instruction ([`leaf_step`]): the result is a
/// lower bound of the minimum, exact wherever it is at most `floor` (a shadow ray's
/// floor, `Tracer::soft_shadow`; `T::INFINITY` for the exact value).
pub(crate) fn eval_staged<T: Real, V: StackValue<T>>(
    tape: &Tape,
    p: V3<T>,
    stack: &mut Vec<V>,
    first: usize,
    stages: Stages,
    floor: T,
) -> (V, u64, usize) {
    if stages.has(Stage::Objects) && tape.bvh.used(tape.objects.len()) {
        return eval_hierarchy(tape, p, stack, first, stages, floor);
    }
    let n = tape.objects.len();
    let (v, evals, winner, _) = eval_objects(tape, n, |k| k, p, stack, first, floor, None, stages);
    (v, evals, winner)
}

/// [`eval_culled`] over the tape's [`Bvh`]: object `first`, the unbounded objects, then
/// the hierarchy depth first, the nearer child first; objects' and cells' bounds above
/// `floor` stand for values, as in [`eval_staged`].
fn eval_hierarchy<T: Real, V: StackValue<T>>(
    tape: &Tape,
    p: V3<T>,
    stack: &mut Vec<V>,
    first: usize,
    stages: Stages,
    floor: T,
) -> (V, u64, usize) {
    let Bvh { nodes, order, unbounded } = &tape.bvh;
    let at = glam::DVec3::new(p.x.f64(), p.y.f64(), p.z.f64());
    let first = first.min(tape.objects.len() - 1);
    let value = |i: usize, stack: &mut Vec<V>, rival: T| {
        let (code, bound, ball) = staged_code(tape, i, p, None, T::INFINITY, stages);
        let (v, ran, _) = leaf_step(tape, code, bound, ball, p, None, floor, rival, stack, stages);
        (v, ran)
    };
    let (mut best, mut evals) = value(first, stack, T::INFINITY);
    let mut best_i = first;
    let mut visit = |i: usize, best: &mut V, best_i: &mut usize| {
        let lb = T::of(tape.objects[i].bounds.lower_bound(at));
        if i == first || skippable(lb, i, best.dist(), *best_i) {
            return;
        }
        if lb > floor {
            if improves(lb, i, best.dist(), *best_i) {
                (*best, *best_i) = (V::leaf(tape, 0, lb), i);
            }
            return;
        }
        let (v, ran) = value(i, stack, best.dist());
        evals += ran;
        if improves(v.dist(), i, best.dist(), *best_i) {
            (*best, *best_i) = (v, i);
        }
    };
    for &i in unbounded {
        visit(i as usize, &mut best, &mut best_i);
    }
    let mut todo = [(0u32, f64::NEG_INFINITY); MAX_BVH_DEPTH];
    let mut len = usize::from(!nodes.is_empty());
    while len > 0 {
        len -= 1;
        let (k, lb) = todo[len];
        if T::of(lb) > best.dist() {
            continue;
        }
        let node = &nodes[k as usize];
        if node.count > 0 {
            for &i in &order[node.first as usize..(node.first + node.count) as usize] {
                visit(i as usize, &mut best, &mut best_i);
            }
            continue;
        }
        let child = |c: u32| (c, nodes[c as usize].bounds.lower_bound(at));
        let children = [child(node.first), child(node.first + 1)];
        // The nearer child is taken first: it lowers the minimum sooner.
        let [near, far] = if children[1].1 < children[0].1 { [children[1], children[0]] } else { children };
        todo[len] = far;
        todo[len + 1] = near;
        len += 2;
    }
    (best, evals, best_i)
}

/// [`eval_culled`] for a primary ray over the objects of `list` alone (ascending
/// indices, a tile's list): their minimum, which is the scene's value only where the
/// others cannot be nearer. `first` and the winner are positions in `list`.
///
/// Where an object's cell bound at `p` (`Cell::Leaf::bound`) is above `floor`, that
/// bound stands for the object's value, one evaluation: the result is then a lower
/// bound of the minimum, exact wherever it is at most `floor`. A primary ray passes its
/// hit tolerance, so that every step decides hit or miss as the exact value would.
///
/// Also the reach of the step from `p`, as a distance (the march steps as far as a value
/// this large would take it), for the ray `ray` describes: the value itself, or beyond
/// it where the value is a cell bound, since a bound holds over a ball about its cell's
/// centre and the ray is clear up to where it leaves that ball.
#[allow(clippy::too_many_arguments)]
pub(crate) fn eval_reach<'a, T: Real>(
    tape: &'a Tape,
    list: &[u32],
    p: V3<T>,
    ray: &mut RayState<'a, T>,
    stack: &mut Vec<T>,
    first: usize,
    floor: T,
    stages: Stages,
) -> (T, u64, usize, T) {
    // A tile of one object, and a point deep in the ray's last leaf: that leaf, straight
    // away.
    if let (&[k], Some(l)) = (list, &ray.leaf)
        && l.object == k as usize
        && l.holds(p)
    {
        let (code, bound, ball) = l.reused(p, floor);
        let (v, ran, reach) = leaf_step(tape, code, bound, ball, p, Some(ray), floor, T::INFINITY, stack, stages);
        return (v, ran, 0, T::INFINITY.min(reach));
    }
    eval_objects(tape, list.len(), |k| list[k] as usize, p, stack, first, floor, Some(ray), stages)
}

/// The culled minimum over objects `object(0..n)`, ascending; `first` and the winner are
/// positions, and ties go to the lower position. With a `ray` (unit direction, cone), also
/// the step's reach ([`eval_reach`]); else that is the value. Only the `stages` that
/// skip objects, run prunes or use regions are taken.
#[allow(clippy::too_many_arguments)]
fn eval_objects<'a, T: Real, V: StackValue<T>>(
    tape: &'a Tape,
    n: usize,
    object: impl Fn(usize) -> usize,
    p: V3<T>,
    stack: &mut Vec<V>,
    first: usize,
    floor: T,
    mut ray: Option<&mut RayState<'a, T>>,
    stages: Stages,
) -> (V, u64, usize, T) {
    if n == 0 {
        let v = V::nothing();
        return (v, 0, 0, v.dist());
    }
    // Without a ray (`eval_staged`), bounds above the floor stand for an object's value.
    let bounds_stand_in = ray.is_none();
    // Object `at`'s value, the instructions that took, and the reach of its step.
    let mut visit = |at: usize, stack: &mut Vec<V>, rival: T| {
        let (code, bound, ball) =
            staged_code(tape, at, p, ray.as_deref_mut().map(|r| &mut r.leaf), floor.min(rival), stages);
        let (v, ran, reach) = leaf_step(tape, code, bound, ball, p, ray.as_deref(), floor, rival, stack, stages);
        (v, ran, reach.max(super::clip::copies_reach(tape, at, p, ray.as_deref(), floor, stages)))
    };
    // One object, as most tiles of a scene of few objects list: nothing to order or skip.
    if n == 1 {
        let (v, ran, reach) = visit(object(0), stack, T::INFINITY);
        return (v, ran, 0, T::INFINITY.min(reach));
    }
    let mut reach = T::INFINITY;
    // `p` in f64 for the bounds, made at the second object.
    let mut p64 = None;
    let first = first.min(n - 1);
    let mut best: Option<(V, usize)> = None;
    let mut evals = 0;
    for k in 0..n {
        let i = match k {
            0 => first,
            _ if k <= first => k - 1,
            _ => k,
        };
        let at = object(i);
        let o = &tape.objects[at];
        let mut rival = T::INFINITY;
        if let Some((b, bi)) = best.filter(|_| stages.has(Stage::Objects)) {
            let at = *p64.get_or_insert_with(|| glam::DVec3::new(p.x.f64(), p.y.f64(), p.z.f64()));
            let lb = T::of(o.bounds.lower_bound(at));
            if skippable(lb, i, b.dist(), bi) {
                reach = reach.min(lb);
                continue;
            }
            if bounds_stand_in && lb > floor {
                if improves(lb, i, b.dist(), bi) {
                    best = Some((V::leaf(tape, 0, lb), i));
                }
                continue;
            }
            rival = b.dist();
        }
        let (v, ran, r) = visit(at, stack, rival);
        evals += ran;
        reach = reach.min(r);
        if best.is_none_or(|(b, bi)| improves(v.dist(), i, b.dist(), bi)) {
            best = Some((v, i));
        }
    }
    #[expect(clippy::expect_used, reason = "n > 0, and the first object visited is never skipped")]
    let (v, i) = best.expect("an object list is not empty");
    (v, evals, i, reach)
}

/// One object's value at `p` from its `code` and its lower `bound` there (with its cell's
/// bound at the centre and `p` less that centre, the `ball`, where it has one), the
/// instructions that took, and the step's reach for the primary `ray`
/// ([`eval_reach`]): the bound stands for the value where it is above `floor` and the
/// code is longer than [`EXACT_LEAF_CODE`], and, with no instruction run, where it is
/// above `rival`, the minimum of the objects visited before: the object then cannot win.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn leaf_step<T: Real, V: StackValue<T>>(
    tape: &Tape,
    code: Code,
    bound: T,
    ball: Option<(T, V3<T>)>,
    p: V3<T>,
    ray: Option<&RayState<'_, T>>,
    floor: T,
    rival: T,
    stack: &mut Vec<V>,
    stages: Stages,
) -> (V, u64, T) {
    let use_bound = bound > floor && code.len() > EXACT_LEAF_CODE as usize;
    let (v, ran) = if bound > rival {
        (V::leaf(tape, 0, bound), 0)
    } else if use_bound {
        (V::leaf(tape, 0, bound), 1)
    } else {
        run(tape, code, p, stack, stages.has(Stage::Prunes))
    };
    // The ball's reach holds wherever the bound is above the floor, whatever the value.
    let reach = match (ray, ball) {
        (Some(r), Some((value, e))) if bound > floor => ball_reach(value, bound, e, r.dir, r.cone, floor).max(v.dist()),
        _ => v.dist(),
    };
    (v, ran, reach)
}

/// Whether an object at position `i` whose bounds give `lb` cannot change the minimum
/// `best` of position `best_i`, ties going to the lower position (`object_skippable` in
/// `objects.wgsl`).
fn skippable<T: Real>(lb: T, i: usize, best: T, best_i: usize) -> bool {
    lb > best || (lb == best && i > best_i)
}

/// Whether the value `d` at position `i` replaces the minimum `best` of position
/// `best_i`, under the same tie rule (`improves` in `objects.wgsl`).
fn improves<T: Real>(d: T, i: usize, best: T, best_i: usize) -> bool {
    d < best || (d == best && i < best_i)
}

/// The reach, as a distance, of a step from `p` inside a cell whose bound is `value` at
/// its centre, `e = p - centre`: the object is above the tolerance `floor + cone s` at `s`
/// along the ray within the ball of radius `(value - floor) / (1 + 2 cone)` about the
/// centre, so the ray is clear to the ball's far side; at least the bound `at_p` at `p`.
fn ball_reach<T: Real>(value: T, at_p: T, e: V3<T>, dir: V3<T>, cone: T, floor: T) -> T {
    let rho = (value - floor) / (T::ONE + T::of(2.0) * cone);
    let b = e.dot(dir);
    let c = e.dot(e) - rho * rho;
    if c >= T::ZERO {
        return at_p;
    }
    let exit = (b * b - c).sqrt() - b;
    (exit * (T::ONE + cone) + floor).max(at_p)
}

/// The leaf cell that a primary ray's last lookup found, which its next step reuses while
/// the ray stays inside it, skipping the descent: the object (its index in the tape),
/// the leaf's level, index at that level and centre in the cube's units, its code, its
/// bound at its centre, and its box in world space shrunk by [`INSIDE_MARGIN`].
#[derive(Clone, Debug)]
pub(crate) struct Leaf<'a, T> {
    object: usize,
    cube: Cube<T>,
    level: u32,
    index: [u32; 3],
    centre: [T; 3],
    code: Code<'a>,
    value: T,
    inner: [V3<T>; 2],
}

/// How far inside a leaf's faces, relative to its cube's radius and centre's largest
/// coordinate, a point is in that leaf by the lookup's `T` arithmetic as well, whose
/// rounding moves a face by under `1e-6` of them.
const INSIDE_MARGIN: f64 = 1e-5;

impl<'a, T: Real> Leaf<'a, T> {
    /// Whether `p` is inside the leaf's shrunk box, so inside the leaf.
    fn holds(&self, p: V3<T>) -> bool {
        let [lo, hi] = self.inner;
        p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y && p.z > lo.z && p.z < hi.z
    }

    /// [`object_code`]'s answer at `p`, in the cube's units `u`, inside this leaf.
    fn at(&self, u: [T; 3]) -> (Code<'a>, T, Option<(T, V3<T>)>) {
        let e = map3([0, 1, 2], |k| (u[k] - self.centre[k]) * self.cube.radius);
        let e = V3 { x: e[0], y: e[1], z: e[2] };
        (self.code.clone(), self.value - e.length(), Some((self.value, e)))
    }

    /// [`object_code`]'s answer at `p`, which [`Self::holds`], for `need`: without the
    /// bound where the leaf's bound at its centre is not above `need`, since the bound at
    /// `p` is no larger.
    fn reused(&self, p: V3<T>, need: T) -> (Code<'a>, T, Option<(T, V3<T>)>) {
        if self.value <= need {
            return (self.code.clone(), -T::INFINITY, None);
        }
        let q = (p - self.cube.centre) * self.cube.inv;
        self.at([q.x, q.y, q.z])
    }
}

/// An object's cell cube in `T`, as the kernel packs it: its centre, `1 / radius` rounded
/// once, and its radius.
#[derive(Clone, Copy, Debug)]
struct Cube<T> {
    centre: V3<T>,
    inv: T,
    radius: T,
}

/// What an object's evaluation needs to know of the primary ray it serves: the unit
/// direction and pixel cone that a step's reach needs, and the leaf it was last in.
pub(crate) struct RayState<'a, T> {
    pub dir: V3<T>,
    pub cone: T,
    pub leaf: Option<Leaf<'a, T>>,
}

/// [`object_code`] where the regions run, else the object's instructions, with no bound.
#[inline(always)]
fn staged_code<'a, T: Real>(
    tape: &'a Tape,
    k: usize,
    p: V3<T>,
    leaf: Option<&mut Option<Leaf<'a, T>>>,
    need: T,
    stages: Stages,
) -> (Code<'a>, T, Option<(T, V3<T>)>) {
    if stages.has(Stage::Regions) {
        return object_code(tape, k, p, leaf, need);
    }
    let o = &tape.objects[k];
    (Code::Range(o.start as usize..o.end as usize), -T::INFINITY, None)
}

/// The code that evaluates object `o`, index `k` of the tape, at `p`, and a lower bound
/// of its value there: the pruned code of the leaf cell that holds `p` with the cell's
/// bound at `p`, where the object has cells and `p` is inside their cube; else its
/// instructions and `-inf`. With a cell, also the cell's bound at its centre and `p` less
/// that centre, for the step's reach. `leaf` is the ray's last leaf, reused where `p` is
/// in it, and replaced by this one. The bound is only needed above `need` (the lower of
/// the floor and the minimum so far): where the reused leaf's bound at its centre is
/// not, the bound at `p` is given as `-inf`.
///
/// The lookup runs in `T` on the packed values (`1 / radius` rounded once), as the kernel
/// does (`object_code` in `objects.wgsl`): `p`'s cell at the deepest level, as integer
/// coordinates, whose bits from the top pick the child at each level of the descent.
#[inline(always)]
pub(super) fn object_code<'a, T: Real>(
    tape: &'a Tape,
    k: usize,
    p: V3<T>,
    leaf: Option<&mut Option<Leaf<'a, T>>>,
    need: T,
) -> (Code<'a>, T, Option<(T, V3<T>)>) {
    let o = &tape.objects[k];
    let range = (Code::Range(o.start as usize..o.end as usize), -T::INFINITY, None);
    if let Some(f) = o.fold {
        return fold_code(tape, k, &tape.folds[f as usize], p);
    }
    let Some(node) = o.cells else { return range };
    let last = leaf.as_deref().and_then(|l| l.as_ref()).filter(|l| l.object == k);
    if let Some(l) = last
        && l.holds(p)
    {
        return l.reused(p, need);
    }
    let cube = last.map_or_else(
        || {
            let (b, c) = (&o.bounds, |x: f64| T::of(x));
            Cube {
                centre: v3(c(b.center.x), c(b.center.y), c(b.center.z)),
                inv: c(1.0 / b.radius),
                radius: c(b.radius),
            }
        },
        |l| l.cube,
    );
    let q = (p - cube.centre) * cube.inv;
    let u = [q.x, q.y, q.z];
    if u.iter().any(|x| x.abs() > T::ONE) {
        return range;
    }
    let cells = T::of((1u32 << CELL_DEPTH) as f64);
    let half = T::of(0.5);
    let at = map3(u, |x| (((x + T::ONE) * half * cells).f64() as u32).min((1 << CELL_DEPTH) - 1));
    if let Some(l) = last
        && (0..3).all(|i| at[i] >> (CELL_DEPTH - l.level) == l.index[i])
    {
        return l.at(u);
    }
    let Some(found) = tape.leaf_of(node, at) else { return range };
    let level = found.level;
    let code = match found.start == found.end {
        true => range.0,
        false => Code::Cell(&tape.cell_code[found.start as usize..found.end as usize]),
    };
    let index = map3(at, |x| x >> (CELL_DEPTH - level));
    // Its centre in the cube's units, from its index at its level.
    let size = T::of((1u32 << level) as f64);
    let centre = map3(index, |i| (T::of(i as f64) + half) / size * T::of(2.0) - T::ONE);
    let inner = inner_box(&o.bounds, level, index);
    let l = Leaf { object: k, cube, level, index, centre, code, value: T::of(found.bound), inner };
    let out = l.at(u);
    if let Some(slot) = leaf {
        *slot = Some(l);
    }
    out
}

/// [`object_code`] for object `k`, whose copies share their cells through `fold`: the
/// leaf of its class's tree that holds `p` folded into its own copy, found as in an
/// object's own cube (no leaf is kept for reuse: the next step may be in another copy);
/// outside that cube, the object's instructions and the bound from the box of every
/// copy, as a ball of no offset (`fold_code` in `shaders/folds.wgsl`).
#[inline(always)]
fn fold_code<'a, T: Real>(tape: &'a Tape, k: usize, fold: &Fold, p: V3<T>) -> (Code<'a>, T, Option<(T, V3<T>)>) {
    let o = &tape.objects[k];
    let range = Code::Range(o.start as usize..o.end as usize);
    let (tree, u, sign) = match tape.fold_at(fold, T::of(1.0 / o.bounds.stretch), p) {
        FoldAt::Outside(bound) => return (range, bound, Some((bound, V3::splat(T::ZERO)))),
        FoldAt::Cube { tree, u, sign } => (&fold.trees[tree], u, sign),
    };
    let cells = T::of((1u32 << CELL_DEPTH) as f64);
    let half = T::of(0.5);
    let at = map3(u, |x| (((x + T::ONE) * half * cells).f64() as u32).min((1 << CELL_DEPTH) - 1));
    let Some(found) = tape.leaf_of(tree.root, at) else { return (range, -T::INFINITY, None) };
    let code = match found.start == found.end {
        true => range,
        false => Code::Cell(&tape.cell_code[found.start as usize..found.end as usize]),
    };
    let size = T::of((1u32 << found.level) as f64);
    let centre = map3(at, |i| (T::of((i >> (CELL_DEPTH - found.level)) as f64) + half) / size * T::of(2.0) - T::ONE);
    let e = tape.fold_vector(fold, v3(u[0] - centre[0], u[1] - centre[1], u[2] - centre[2]) * T::of(tree.half), sign);
    let value = T::of(found.bound);
    (code, value - e.length(), Some((value, e)))
}

/// The world box of the cell of `index` at `level` of the cube about `bounds`, shrunk by
/// [`INSIDE_MARGIN`].
fn inner_box<T: Real>(bounds: &Bounds, level: u32, index: [u32; 3]) -> [V3<T>; 2] {
    let (c, r) = (bounds.center, bounds.radius);
    let margin = INSIDE_MARGIN * (r + c.abs().max_element());
    let size = (1u32 << level) as f64;
    let side = |i: u32, a: usize, e: f64| T::of(c[a] + r * ((i as f64 + e) / size * 2.0 - 1.0));
    let corner = |e: f64, m: f64| {
        let x = map3([0, 1, 2], |a| side(index[a], a, e) + T::of(m * margin));
        v3(x[0], x[1], x[2])
    };
    [corner(0.0, 1.0), corner(1.0, -1.0)]
}

/// `f` over the three entries of `a`: `[T; 3]::map`, which the compiler leaves out of
/// line in this hot path.
#[inline(always)]
fn map3<A: Copy, B>(a: [A; 3], f: impl Fn(A) -> B) -> [B; 3] {
    [f(a[0]), f(a[1]), f(a[2])]
}
