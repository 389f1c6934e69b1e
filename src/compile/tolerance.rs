//! Tolerant pruning: a leaf's code leaves out the far operands of smooth blends whose
//! whole effect on the object's value inside the cell is under a tolerance, with a bound
//! that proves it (`docs/architecture.md`, Regions, Tolerance).
//!
//! **Why.** Exact pruning drops an operand only where it is beyond its blend's support.
//! A chain of smooth unions whose spheres approach a cell one by one keeps every sphere
//! of the approach: each lies within the support of the next. Yet each far operand's
//! effect on the root shrinks with each blend above it, since a far operand's weight in
//! a smooth blend is under a half.
//!
//! **Choosing.** Every blend here is `o smin(p, q)` with `p = sa a`, `q = sb b` and
//! signs `o, sa, sb` ([`MinForm`]). Where `q` lies at least `x >= 0` above `p` over the
//! cell, `o p` stands for the blend within the kernel's deviation `dev(x)`, and that
//! change reaches the root scaled by the product of the weights of the blends on the way,
//! each bounded over the cell (its *gain*). A walk from the root leaves a far operand out
//! while the gain times `dev` summed over what it left out stays under the tolerance, and
//! the gain times the operand's weight, its share of the materials' mix, stays under
//! [`WEIGHT_TOLERANCE`] over the spread of the object's materials (any share where they
//! are all one).
//!
//! **Proving.** The walk's gains are first-order. A second pass bounds the difference
//! of the pruned code from the object's, bottom up, as an interval `Δ` per node: a kept
//! blend changes by `w Δp + (1 - w) Δq` for some weight `w` of the first operand taken
//! between the original values and the changed ones (the mean value theorem), so by the
//! hull of that at the bounds of `w` over the widened intervals; a left-out blend changes
//! by its kept operand's `Δ` and `[0, dev]` more. A code whose root's `Δ` is not within
//! the tolerance is not used.

use super::walk::{Interval, Keep, Scratch};
use super::{Instr, Tape};
use crate::scene::{BlendOp, SmoothKernel, ValueForm};

/// The most that the materials' mix (albedo, roughness, metalness) may change where
/// operands are left out (to first order): a thousandth, under half a step of an 8-bit
/// channel.
const WEIGHT_TOLERANCE: f64 = 1.0 / 1024.0;

/// A blend as `out smin(a a, b b)`: the signs, and whether the second operand may be
/// left out as well as the first (a subtraction's first may not: `-b` is no operand).
#[derive(Clone, Copy)]
struct MinForm {
    out: f64,
    a: f64,
    b: f64,
    drop_first: bool,
}

/// `op` as a smooth (or hard) minimum of its operands, signed; `None` for the xor.
fn min_form(op: BlendOp) -> Option<MinForm> {
    let form = |out, a, b, drop_first| Some(MinForm { out, a, b, drop_first });
    match op {
        BlendOp::Union | BlendOp::SmoothUnion => form(1.0, 1.0, 1.0, true),
        BlendOp::Intersection | BlendOp::SmoothIntersection => form(-1.0, -1.0, -1.0, true),
        BlendOp::Subtraction | BlendOp::SmoothSubtraction => form(-1.0, -1.0, 1.0, false),
        BlendOp::Xor => None,
    }
}

/// A smooth minimum's kernel in world units (`field::blends::smooth_min`).
#[derive(Clone, Copy)]
enum Kernel {
    Hard,
    /// The support `s` and the power `n`: `smin = min - h^n s / (2 n)`, `h = 1 - x / s`.
    Polynomial(f64, i32),
    /// `smin = -k log2(2^(-a/k) + 2^(-b/k))`.
    Exponential(f64),
}

impl Kernel {
    fn of(op: BlendOp, kernel: SmoothKernel, k: f64) -> Kernel {
        match (op.is_smooth() && k > 0.0, kernel) {
            (false, _) => Kernel::Hard,
            (true, SmoothKernel::Quadratic) => Kernel::Polynomial(4.0 * k, 2),
            (true, SmoothKernel::Cubic) => Kernel::Polynomial(6.0 * k, 3),
            (true, SmoothKernel::Exponential) => Kernel::Exponential(k),
        }
    }

    /// How far the smooth minimum lies below its nearer operand where the other is `x >= 0`
    /// above it.
    fn dev(self, x: f64) -> f64 {
        match self {
            Kernel::Hard => 0.0,
            Kernel::Polynomial(s, n) => {
                let h = (1.0 - x / s).max(0.0);
                if n == 2 { h * h * s * 0.25 } else { h * h * h * s / 6.0 }
            }
            Kernel::Exponential(k) => k * (-x / k).exp2().ln_1p() / std::f64::consts::LN_2,
        }
    }

    /// The weight of the farther operand where it is `x > 0` above the other.
    fn far_weight(self, x: f64) -> f64 {
        match self {
            Kernel::Hard => 0.0,
            Kernel::Polynomial(s, n) => {
                let h = (1.0 - x / s).max(0.0);
                if n == 2 { 0.5 * h } else { 0.5 * h * h }
            }
            Kernel::Exponential(k) => 1.0 / (1.0 + (x / k).exp2()),
        }
    }

    /// The least and the most weight of the first operand where it is between `lo` and
    /// `hi` above the second (that weight falls as it rises).
    fn first_weights(self, lo: f64, hi: f64) -> (f64, f64) {
        let at = |x: f64| if x > 0.0 { self.far_weight(x) } else { 1.0 - self.far_weight(-x) };
        match self {
            _ if lo.is_nan() || hi.is_nan() => (0.0, 1.0),
            Kernel::Hard => (if hi < 0.0 { 1.0 } else { 0.0 }, if lo > 0.0 { 0.0 } else { 1.0 }),
            _ => (at(hi), at(lo)),
        }
    }
}

/// How far a pruned code may lie from the code it prunes: in value, and in the share of
/// the materials' mix that its left-out operands held. The tolerant walk spends it as
/// it leaves operands out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Tolerance {
    pub value: f64,
    pub weight: f64,
}

impl Tolerance {
    /// Exact pruning.
    pub const EXACT: Tolerance = Tolerance { value: 0.0, weight: 0.0 };

    /// Value `value`, and a share of the mix that changes it by at most
    /// [`WEIGHT_TOLERANCE`] for materials whose channels spread over `spread`.
    pub fn new(value: f64, spread: f64) -> Tolerance {
        Tolerance { value, weight: if spread > 0.0 { WEIGHT_TOLERANCE / spread } else { f64::INFINITY } }
    }

    /// `f` of each.
    pub fn times(self, f: f64) -> Tolerance {
        Tolerance { value: self.value * f, weight: self.weight * f }
    }

    /// What is left once `spent` is.
    pub fn less(self, spent: Tolerance) -> Tolerance {
        Tolerance { value: self.value - spent.value, weight: self.weight - spent.weight }
    }

    /// The sum.
    pub fn plus(self, other: Tolerance) -> Tolerance {
        Tolerance { value: self.value + other.value, weight: self.weight + other.weight }
    }
}

/// What a tolerant walk makes of one blend that exact pruning keeps whole.
pub(super) struct Choice {
    pub keep: Keep,
    /// The gain of each operand, for the walk below it.
    pub gains: (f64, f64),
    /// The deviation a left-out operand leaves, for [`Tape::tolerant_error`].
    pub dev: f64,
    /// The share of the mix it held, to first order.
    pub share: f64,
}

/// The tolerant walk's choice at a blend of gain `gain` whose operands lie in `a` and
/// `b`, within `left`: it leaves out the far operand where what that costs fits, and
/// spends it.
pub(super) fn choose(
    op: BlendOp,
    kernel: SmoothKernel,
    k: f64,
    a: Interval,
    b: Interval,
    gain: f64,
    left: &mut Tolerance,
) -> Choice {
    let both = Choice { keep: Keep::Both, gains: (gain, gain), dev: 0.0, share: 0.0 };
    let Some(f) = min_form(op) else { return both };
    let kern = Kernel::of(op, kernel, k);
    let (p, q) = (signed(a, f.a), signed(b, f.b));
    // How far the second lies above the first at the least, and the first above it.
    let (over_q, over_p) = (q.lo - p.hi, p.lo - q.hi);
    for (x, keep, ok) in [(over_q, Keep::A, true), (over_p, Keep::B, f.drop_first)] {
        if ok && x >= 0.0 {
            let dev = kern.dev(x);
            let (cost, share) = (gain * dev, gain * kern.far_weight(x));
            if cost <= left.value && share <= left.weight {
                left.value -= cost;
                left.weight -= share;
                return Choice { keep, gains: (gain, gain), dev, share };
            }
        }
    }
    let (least, most) = kern.first_weights(over_p, p.hi - q.lo);
    Choice { gains: (gain * most, gain * (1.0 - least)), ..both }
}

/// `x` times `sign` (1 or -1).
fn signed(x: Interval, sign: f64) -> Interval {
    if sign > 0.0 { x } else { Interval { lo: -x.hi, hi: -x.lo } }
}

/// The interval sum of `x` and `d`.
fn plus(x: Interval, d: Interval) -> Interval {
    Interval { lo: x.lo + d.lo, hi: x.hi + d.hi }
}

/// The hull of `x` and `x + d`: where the mean value theorem's point lies.
fn widened(x: Interval, d: Interval) -> Interval {
    Interval { lo: x.lo + d.lo.min(0.0), hi: x.hi + d.hi.max(0.0) }
}

impl Tape {
    /// The widest range of any material channel (albedo, roughness, metalness) over the
    /// primitives of `code`.
    pub(super) fn material_spread(&self, code: &[u32]) -> f64 {
        let (mut lo, mut hi) = ([f32::INFINITY; 5], [f32::NEG_INFINITY; 5]);
        for &i in code {
            if let Instr::Primitive { material, .. } = self.instrs[i as usize] {
                let m = &self.materials[material as usize];
                let c = [m.albedo.x, m.albedo.y, m.albedo.z, m.roughness, m.metalness];
                for k in 0..5 {
                    (lo[k], hi[k]) = (lo[k].min(c[k]), hi[k].max(c[k]));
                }
            }
        }
        (0..5).map(|k| (hi[k] - lo[k]) as f64).fold(0.0, f64::max)
    }

    /// A bound of how far the code that `s.keep` marks (from a tolerant walk over `code`
    /// for the sphere of `radius`, with the deviations it left in `s.dev`) lies from
    /// `code`'s own value over that sphere (`compile::tolerance`, Proving).
    pub(super) fn tolerant_error(&self, code: &[u32], radius: f64, s: &mut Scratch) -> f64 {
        let zero = Interval { lo: 0.0, hi: 0.0 };
        s.delta.clear();
        s.delta.resize(code.len(), zero);
        for (pos, &ix) in code.iter().enumerate() {
            let (op, kernel, param, swapped) = match self.instrs[ix as usize] {
                Instr::Blend { op, kernel, param, swapped, .. } => (op, kernel, param, swapped),
                // Rounding moves with its child; the onion's `|d|` too where the child
                // keeps its sign over the sphere (with its change), and else by at most
                // as much either way; a warp's bound, which grows with its child's value
                // at a slope of at most 1, the same way by at most as much.
                Instr::Modifier { kind, .. } => {
                    let d = s.delta[pos - 1];
                    let x = widened(s.interval(pos - 1, radius), d);
                    let m = d.lo.abs().max(d.hi.abs());
                    s.delta[pos] = match kind.value_form() {
                        Some(ValueForm::Offset) | None => d,
                        Some(ValueForm::Shell) if x.lo >= 0.0 => d,
                        Some(ValueForm::Shell) if x.hi <= 0.0 => signed(d, -1.0),
                        Some(ValueForm::Shell) => Interval { lo: -m, hi: m },
                        Some(ValueForm::Warp) => Interval { lo: d.lo.min(0.0), hi: d.hi.max(0.0) },
                    };
                    continue;
                }
                _ => continue,
            };
            let second = pos - 1;
            let first = s.start[second] as usize - 1;
            let (a, b) = if swapped { (second, first) } else { (first, second) };
            let (da, db) = (s.delta[a], s.delta[b]);
            let Some(f) = min_form(op) else {
                let m = da.lo.abs().max(da.hi.abs()).max(db.lo.abs()).max(db.hi.abs());
                s.delta[pos] = Interval { lo: -m, hi: m };
                continue;
            };
            let out = |d: Interval| signed(d, f.out);
            let dev = Interval { lo: 0.0, hi: s.dev[pos] };
            s.delta[pos] = match (s.keep[pos], s.keep[a], s.keep[b]) {
                (true, _, _) => {
                    let (p, q) = (signed(s.interval(a, radius), f.a), signed(s.interval(b, radius), f.b));
                    let (dp, dq) = (signed(da, f.a), signed(db, f.b));
                    let (p, q) = (widened(p, dp), widened(q, dq));
                    let kern = Kernel::of(op, kernel, self.params[param as usize]);
                    let (least, most) = kern.first_weights(p.lo - q.hi, p.hi - q.lo);
                    let mix = |w: f64, x: f64, y: f64| w * x + (1.0 - w) * y;
                    let lo = mix(least, dp.lo, dq.lo).min(mix(most, dp.lo, dq.lo));
                    let hi = mix(least, dp.hi, dq.hi).max(mix(most, dp.hi, dq.hi));
                    out(Interval { lo, hi })
                }
                (false, true, _) => plus(da, out(dev)),
                (false, _, true) => plus(db, out(dev)),
                _ => zero,
            };
        }
        let root = s.delta[code.len() - 1];
        let e = root.lo.abs().max(root.hi.abs());
        if e.is_nan() { f64::INFINITY } else { e }
    }
}
