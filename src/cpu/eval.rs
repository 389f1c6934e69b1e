//! The reference tape interpreter: a postorder stack machine, generic over precision and
//! over what travels on the stack ([`StackValue`]). `shaders/eval.wgsl` is the WGSL twin.

use super::value::{Sample, StackValue};
use crate::compile::{Instr, PruneLane, Tape};
use crate::field::{blend, modifier, primitive};
use crate::real::{Real, V3, v3};
use crate::scene::PrimitiveKind;

/// Evaluates the whole tape at `p`, using `stack` as scratch (its capacity is kept
/// between calls).
pub fn eval<T: Real, V: StackValue<T>>(tape: &Tape, p: V3<T>, stack: &mut Vec<V>) -> V {
    if tape.objects.is_empty() {
        return V::nothing();
    }
    eval_range(tape, 0..tape.len(), p, stack)
}

/// Runs instructions `range` of the tape, which must compute one value. Prunes are not
/// taken: this is the canonical definition that the pruned evaluation must equal.
pub fn eval_range<T: Real, V: StackValue<T>>(
    tape: &Tape,
    range: std::ops::Range<usize>,
    p: V3<T>,
    stack: &mut Vec<V>,
) -> V {
    run(tape, Code::Range(range), p, stack, false).0
}

/// Instructions to run: a range of the tape, or a cell's pruned code (indices into it).
#[derive(Clone, Debug)]
pub(super) enum Code<'a> {
    Range(std::ops::Range<usize>),
    Cell(&'a [u32]),
}

impl Code<'_> {
    /// How many instructions it holds, prunes included.
    pub fn len(&self) -> usize {
        match self {
            Code::Range(r) => r.len(),
            Code::Cell(c) => c.len(),
        }
    }
}

/// Whether a prune of parameters `q` fires at `p` over the value `top`, computed in `T`
/// from the packed parameters as the kernel does.
fn prune_fires<T: Real>(q: &[f64], p: V3<T>, top: T) -> bool {
    let lane = |l: PruneLane| T::of(q[l.at()]);
    let c = PruneLane::Center.at();
    let outside = (p - v3(T::of(q[c]), T::of(q[c + 1]), T::of(q[c + 2]))).length() - lane(PruneLane::Radius);
    outside > T::ZERO && outside * lane(PruneLane::InvStretch) > lane(PruneLane::Sign) * top + lane(PruneLane::Margin)
}

/// Runs `code`, taking prunes when `prune` is set; returns the value and the
/// instructions run (prunes that are not taken are not run).
pub(super) fn run<T: Real, V: StackValue<T>>(
    tape: &Tape,
    code: Code,
    p: V3<T>,
    stack: &mut Vec<V>,
    prune: bool,
) -> (V, u64) {
    match code {
        Code::Range(r) => run_over(tape, r, |pc| pc, p, stack, prune),
        Code::Cell(c) => run_over(tape, 0..c.len(), |pc| c[pc] as usize, p, stack, false),
    }
}

/// Runs the instructions `at(pc)` for `pc` in `pcs`.
fn run_over<T: Real, V: StackValue<T>>(
    tape: &Tape,
    pcs: std::ops::Range<usize>,
    at: impl Fn(usize) -> usize,
    p: V3<T>,
    stack: &mut Vec<V>,
    prune: bool,
) -> (V, u64) {
    // One primitive, the code of most cells, and a blend of two, of most seams: no stack.
    match pcs.len() {
        1 => {
            if let Some(v) = leaf(tape, tape.instrs[at(pcs.start)], p) {
                return (v, 1);
            }
        }
        3 => {
            if let Instr::Blend { op, kernel, swapped, param, .. } = tape.instrs[at(pcs.start + 2)]
                && let Some(first) = leaf::<T, V>(tape, tape.instrs[at(pcs.start)], p)
                && let Some(second) = leaf(tape, tape.instrs[at(pcs.start + 1)], p)
            {
                let (a, b) = if swapped { (second, first) } else { (first, second) };
                let (d, w) = blend(op, kernel, T::of(tape.params[param as usize]), a.dist(), b.dist());
                return (V::blend(a, b, d, w), 3);
            }
        }
        _ => {}
    }
    stack.clear();
    let mut ran = 0;
    let mut pc = pcs.start;
    while pc < pcs.end {
        let i = tape.instrs[at(pc)];
        pc += 1;
        let q = &tape.params[i.param() as usize..];
        match i {
            Instr::Primitive { kind, transform, material, .. } => {
                stack.push(V::leaf(tape, material, primitive_at(tape, kind, transform, q, p)));
            }
            Instr::Blend { op, kernel, swapped, .. } => {
                let (top, second) = (pop(stack), pop(stack));
                let (a, b) = if swapped { (top, second) } else { (second, top) };
                let (d, w) = blend(op, kernel, T::of(q[0]), a.dist(), b.dist());
                stack.push(V::blend(a, b, d, w));
            }
            Instr::Modifier { kind, transform, .. } => {
                let child = pop(stack);
                stack.push(child.modified(modifier(kind, child.dist(), q, || tape.frame_point(transform, p))));
            }
            Instr::Prune { skip, .. } => {
                if !prune {
                    continue;
                }
                #[expect(clippy::expect_used, reason = "compile emits a prune after its blend's first operand")]
                let top = stack.last().expect("a prune follows its first operand").dist();
                if prune_fires(q, p, top) {
                    pc += skip as usize;
                }
            }
        }
        ran += 1;
    }
    (pop(stack), ran)
}

/// The value that instruction `i` pushes at `p` where it is a primitive.
#[inline(always)]
fn leaf<T: Real, V: StackValue<T>>(tape: &Tape, i: Instr, p: V3<T>) -> Option<V> {
    match i {
        Instr::Primitive { kind, transform, material, param, .. } => {
            Some(V::leaf(tape, material, primitive_at(tape, kind, transform, &tape.params[param as usize..], p)))
        }
        _ => None,
    }
}

/// The distance of one primitive instruction (`kind`, its packed parameters `q` and its
/// world-to-local `transform`) at the world point `p`.
#[inline(always)]
pub(super) fn primitive_at<T: Real>(
    tape: &Tape,
    kind: PrimitiveKind,
    transform: Option<u32>,
    q: &[f64],
    p: V3<T>,
) -> T {
    match transform {
        None => primitive(kind, p, q),
        Some(t) => {
            let t = &tape.transforms[t as usize];
            let p = t.domain.map_or(p, |d| tape.unfold(d, p));
            primitive(kind, t.apply(p), q) * T::of(t.scale)
        }
    }
}

#[expect(clippy::expect_used, reason = "a Tape is only what compile made, a balanced postorder program")]
fn pop<V>(stack: &mut Vec<V>) -> V {
    stack.pop().expect("a compiled tape is balanced")
}

/// The signed distance of the compiled scene at `p`, in precision `T`: what a collision
/// or picking query needs, on the CPU. `p` is a `glam::Vec3` for `f32`, a
/// `glam::DVec3` for `f64`, or the crate's own [`V3`] of either.
///
/// ```
/// use sdfmarch::compile::Tape;
/// use sdfmarch::cpu::distance;
/// use sdfmarch::glam::{DVec3, Vec3};
/// use sdfmarch::scene::{Material, Primitive, Scene, Transform};
///
/// # fn main() -> sdfmarch::Result<()> {
/// let mut scene = Scene::new();
/// let m = scene.add_material(Material::new(Vec3::ONE))?;
/// let ball = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m)?;
/// scene.set_transform(ball, Transform::from_translation(Vec3::Y))?;
/// scene.add_root(ball)?;
/// let tape = Tape::compile(&scene)?;
/// assert_eq!(distance(&tape, DVec3::new(0.0, 4.0, 0.0)), 2.0);
/// assert_eq!(distance(&tape, Vec3::new(0.0, 1.0, -0.25)), -0.75);
/// # Ok(())
/// # }
/// ```
pub fn distance<T: Real>(tape: &Tape, p: impl Into<V3<T>>) -> T {
    eval::<T, T>(tape, p.into(), &mut Vec::with_capacity(tape.max_depth as usize))
}

/// The distance at `p` with the material and blend weights there, in precision `T`;
/// `p` as for [`distance`].
pub fn sample<T: Real>(tape: &Tape, p: impl Into<V3<T>>) -> Sample<T> {
    eval::<T, Sample<T>>(tape, p.into(), &mut Vec::with_capacity(tape.max_depth as usize))
}
