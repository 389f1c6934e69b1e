//! The scene's value as the minimum over its objects, skipping each object whose bounds
//! prove it no nearer than the minimum so far. `shaders/objects.wgsl` is the WGSL twin.

use super::eval::run;
use super::value::StackValue;
use crate::compile::Tape;
use crate::real::{Real, V3};

/// The same value as [`eval`](super::eval()), computed as the minimum over the tape's
/// objects, skipping each object whose bounds prove it no nearer than the minimum so far,
/// and running the tape's prunes. Object `first` goes first (pass the last call's winner
/// along a ray: it lowers the minimum early, so more objects are skipped); ties go to the
/// lower index whatever the order, as in the union chain. Returns the value, the
/// instructions it ran, and the winning object.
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
