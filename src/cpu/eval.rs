//! The reference tape interpreter: a postorder stack machine, generic over precision and
//! over what travels on the stack (a distance, or a distance with its material).

use super::real::{Real, V3, v3};
use super::sdf;
use crate::compile::{NO_TRANSFORM, Opcode, Tape};

/// What the stack carries: a bare distance or a [`Sample`].
pub trait StackValue<T: Real>: Copy {
    /// The value a primitive pushes.
    fn leaf(tape: &Tape, material: u32, dist: T) -> Self;
    /// The combination a blend pushes, given its distance and the weight of `a`.
    fn blend(a: Self, b: Self, dist: T, weight_a: T) -> Self;
    /// The distance.
    fn dist(&self) -> T;
    /// The value of a tape with no objects, which draws nothing: distance `+inf`.
    fn nothing() -> Self;
}

impl<T: Real> StackValue<T> for T {
    fn leaf(_: &Tape, _: u32, dist: T) -> Self {
        dist
    }
    fn blend(_: Self, _: Self, dist: T, _: T) -> Self {
        dist
    }
    fn dist(&self) -> T {
        *self
    }
    fn nothing() -> Self {
        T::INFINITY
    }
}

/// A distance with the surface material at that point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<T> {
    /// Signed distance.
    pub dist: T,
    /// Linear albedo.
    pub albedo: V3<T>,
    /// Roughness.
    pub roughness: T,
    /// Metalness.
    pub metalness: T,
    /// The material with the largest weight.
    pub material: u32,
    /// That material's weight, to pick the dominant one.
    weight: T,
}

impl<T: Real> StackValue<T> for Sample<T> {
    fn leaf(tape: &Tape, material: u32, dist: T) -> Self {
        let m = &tape.materials[material as usize];
        Sample {
            dist,
            albedo: v3(T::of(m.albedo.x as f64), T::of(m.albedo.y as f64), T::of(m.albedo.z as f64)),
            roughness: T::of(m.roughness as f64),
            metalness: T::of(m.metalness as f64),
            material,
            weight: T::ONE,
        }
    }
    fn blend(a: Self, b: Self, dist: T, w: T) -> Self {
        // `x w + y (1 - w)` is exact at w = 0 and w = 1, as a hard blend needs.
        let mix = |x: T, y: T| x * w + y * (T::ONE - w);
        let (wa, wb) = (a.weight * w, b.weight * (T::ONE - w));
        let (material, weight) = if wa >= wb { (a.material, wa) } else { (b.material, wb) };
        Sample {
            dist,
            albedo: v3(mix(a.albedo.x, b.albedo.x), mix(a.albedo.y, b.albedo.y), mix(a.albedo.z, b.albedo.z)),
            roughness: mix(a.roughness, b.roughness),
            metalness: mix(a.metalness, b.metalness),
            material,
            weight: weight.max(T::of(1e-30)),
        }
    }
    fn dist(&self) -> T {
        self.dist
    }
    fn nothing() -> Self {
        let zero = T::ZERO;
        Sample {
            dist: T::INFINITY,
            albedo: v3(zero, zero, zero),
            roughness: zero,
            metalness: zero,
            material: u32::MAX,
            weight: zero,
        }
    }
}

/// Evaluates the whole tape at `p`, using `stack` as scratch (its capacity is kept
/// between calls).
pub fn eval<T: Real, V: StackValue<T>>(tape: &Tape, p: V3<T>, stack: &mut Vec<V>) -> V {
    if tape.objects.is_empty() {
        return V::nothing();
    }
    eval_range(tape, 0..tape.len(), p, stack)
}

/// The same value as [`eval`], computed as the minimum over the tape's objects, skipping
/// each object whose bounds prove it no nearer than the minimum so far, and running the
/// tape's prunes. Object `first` goes first (pass the last call's winner along a ray: it
/// lowers the minimum early, so more objects are skipped); ties go to the lower index
/// whatever the order, as in the union chain. Returns the value, the instructions it ran,
/// and the winning object.
pub fn eval_culled<T: Real, V: StackValue<T>>(
    tape: &Tape,
    p: V3<T>,
    stack: &mut Vec<V>,
    first: usize,
) -> (V, u64, usize) {
    eval_objects(tape, tape.objects.len(), |k| k, p, stack, first)
}

/// [`eval_culled`] over the objects of `list` alone (ascending indices, such as a tile's
/// list): their minimum, which is the scene's value only where the others cannot be
/// nearer. `first` and the winner are positions in `list`.
pub fn eval_listed<T: Real, V: StackValue<T>>(
    tape: &Tape,
    list: &[u32],
    p: V3<T>,
    stack: &mut Vec<V>,
    first: usize,
) -> (V, u64, usize) {
    eval_objects(tape, list.len(), |k| list[k] as usize, p, stack, first)
}

/// The culled minimum over objects `object(0..n)`, ascending; `first` and the winner are
/// positions, and ties go to the lower position.
fn eval_objects<T: Real, V: StackValue<T>>(
    tape: &Tape,
    n: usize,
    object: impl Fn(usize) -> usize,
    p: V3<T>,
    stack: &mut Vec<V>,
    first: usize,
) -> (V, u64, usize) {
    if n == 0 {
        return (V::nothing(), 0, 0);
    }
    let p64 = glam::DVec3::new(p.x.f64(), p.y.f64(), p.z.f64());
    let first = first.min(n - 1);
    let mut best: Option<(V, usize)> = None;
    let mut evals = 0;
    for k in 0..n {
        let i = match k {
            0 => first,
            _ if k <= first => k - 1,
            _ => k,
        };
        let o = &tape.objects[object(i)];
        if let Some((b, bi)) = best {
            let lb = T::of(o.bounds.lower_bound(p64));
            if lb > b.dist() || (lb == b.dist() && i > bi) {
                continue;
            }
        }
        let (v, ran) = run(tape, o.start as usize..o.end as usize, p, stack, true);
        evals += ran;
        if best.is_none_or(|(b, bi)| v.dist() < b.dist() || (v.dist() == b.dist() && i < bi)) {
            best = Some((v, i));
        }
    }
    let (v, i) = best.expect("an object list is not empty");
    (v, evals, i)
}

/// Runs instructions `range` of the tape, which must compute one value. Prunes are not
/// taken: this is the canonical definition that the pruned evaluation must equal.
pub fn eval_range<T: Real, V: StackValue<T>>(
    tape: &Tape,
    range: std::ops::Range<usize>,
    p: V3<T>,
    stack: &mut Vec<V>,
) -> V {
    run(tape, range, p, stack, false).0
}

/// Whether prune `i` fires at `p` over the value `top`, computed in `T` from the packed
/// parameters as the kernel does.
fn prune_fires<T: Real>(q: &[f64], p: V3<T>, top: T) -> bool {
    let outside = (p - v3(T::of(q[0]), T::of(q[1]), T::of(q[2]))).length() - T::of(q[3]);
    outside > T::ZERO && outside * T::of(q[4]) > T::of(q[6]) * top + T::of(q[5])
}

/// Runs instructions `range`, taking prunes when `prune` is set; returns the value and
/// the instructions run (prunes that are not taken are not run).
fn run<T: Real, V: StackValue<T>>(
    tape: &Tape,
    range: std::ops::Range<usize>,
    p: V3<T>,
    stack: &mut Vec<V>,
    prune: bool,
) -> (V, u64) {
    stack.clear();
    let mut ran = 0;
    let mut pc = range.start;
    while pc < range.end {
        let i = &tape.instrs[pc];
        pc += 1;
        let q = &tape.params[i.param as usize..];
        match i.op {
            Opcode::Primitive(kind) => {
                let d = if i.transform == NO_TRANSFORM {
                    sdf::primitive(kind, p, q)
                } else {
                    let t = &tape.transforms[i.transform as usize];
                    let m = t.matrix;
                    let row = |r: usize| v3(T::of(m.col(0)[r]), T::of(m.col(1)[r]), T::of(m.col(2)[r]));
                    let local = v3(
                        row(0).dot(p) + T::of(t.offset.x),
                        row(1).dot(p) + T::of(t.offset.y),
                        row(2).dot(p) + T::of(t.offset.z),
                    );
                    sdf::primitive(kind, local, q) * T::of(t.scale)
                };
                stack.push(V::leaf(tape, i.material, d));
            }
            Opcode::Blend(op) => {
                let (top, second) = (pop(stack), pop(stack));
                let (a, b) = if i.swapped { (top, second) } else { (second, top) };
                let (d, w) = sdf::blend(op, i.kernel, T::of(q[0]), a.dist(), b.dist());
                stack.push(V::blend(a, b, d, w));
            }
            Opcode::Prune => {
                if !prune {
                    continue;
                }
                let top = stack.last().expect("a prune follows its first operand").dist();
                if prune_fires(q, p, top) {
                    pc += i.skip as usize;
                }
            }
        }
        ran += 1;
    }
    (pop(stack), ran)
}

fn pop<V>(stack: &mut Vec<V>) -> V {
    stack.pop().expect("a compiled tape is balanced")
}

/// The distance at `p` (allocates its own stack; use [`eval`] in loops).
pub fn distance<T: Real>(tape: &Tape, p: V3<T>) -> T {
    eval::<T, T>(tape, p, &mut Vec::with_capacity(tape.max_depth as usize))
}

/// The distance and material at `p` (allocates its own stack).
pub fn sample<T: Real>(tape: &Tape, p: V3<T>) -> Sample<T> {
    eval::<T, Sample<T>>(tape, p, &mut Vec::with_capacity(tape.max_depth as usize))
}
