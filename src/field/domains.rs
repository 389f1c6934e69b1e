//! The canonical point moves of the modifiers that move points (mirror, repeat, polar
//! repeat, elongation, and the turn of a twist or a bend), generic over precision. `shaders/domains.wgsl` is a line-for-line
//! translation, held to this file function by function by `tests/suite/functions.rs`.

use crate::real::{Real, V3, v3};

/// The domains' one list: each step of a point's way to a primitive's frame that is not a
/// similarity. Its order is the codes' that the kernel's prelude names `DOMAIN_REFLECT`
/// and so on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum DomainOp {
    /// One mirror image: each component along a mirrored axis (`q[4..7]` 1 for those, 0
    /// for the others) taken to its size, then each times `q[0..3]`, 1 or -1. The images
    /// are numbered from the point's own side, so each stands for the same image at a
    /// point and at its reflections (`compile::folds`).
    Reflect,
    /// A point into the frame of one candidate copy of a grid: along each axis, with the
    /// spacing `q[0..3]` (1 where the axis does not repeat), half the count less one
    /// `q[4..7]` (-1 for copies without end), the candidate's offset from the point's own
    /// copy `q[8..11]`, towards the side of that copy the point lies on, the reach of the
    /// candidates' window `q[12..15]` (its offsets are `-m..=m + 1`), which turns to the
    /// other side where it would pass the grid's end, and the child's centre in its copy
    /// `q[16..19]`, about which the copies are told apart.
    Repeat,
    /// A point into the frame of one candidate copy about the y axis: with the copies'
    /// angle `q[1]` (`2 pi / count`) and the candidate's offset `q[2]`, as for `Repeat`.
    Polar,
    /// A point of an elongated child: each component less its clamp to `q[i]..=q[4 + i]`
    /// (`-e..=e` for an extent `e`, so that the child's centre plane along each axis opens
    /// into a slab `2e` thick), both less the frame point of the origin the tape is
    /// rebased to where the step is its chain's first (`Tape::rebased`): the point is
    /// then small near that origin, and so is the bound it lies beyond.
    Elongate,
    /// A point of a twisted or bent child: turned about the unit axis `q[8..11]`, by the
    /// right hand, by `q[0]` times its component along `q[4..7]` radians (a twist's about
    /// y by `rate * y`, a bend's about z by `rate * x`).
    Turn,
}

impl DomainOp {
    /// Every op, in the order of their codes.
    pub const ALL: &[DomainOp] =
        &[DomainOp::Reflect, DomainOp::Repeat, DomainOp::Polar, DomainOp::Elongate, DomainOp::Turn];

    /// The code the kernel knows the op by: its position in [`DomainOp::ALL`].
    pub fn code(self) -> u32 {
        match self {
            DomainOp::Reflect => 0,
            DomainOp::Repeat => 1,
            DomainOp::Polar => 2,
            DomainOp::Elongate => 3,
            DomainOp::Turn => 4,
        }
    }

    /// The snake-case name, for the kernel's constants and functions.
    pub fn name(self) -> &'static str {
        match self {
            DomainOp::Reflect => "reflect",
            DomainOp::Repeat => "repeat",
            DomainOp::Polar => "polar",
            DomainOp::Elongate => "elongate",
            DomainOp::Turn => "turn",
        }
    }
}

/// The point `p` moved by the op `op` with its parameters `q`.
#[inline(always)]
pub fn unfold<T: Real>(op: DomainOp, p: V3<T>, q: &[f64]) -> V3<T> {
    match op {
        DomainOp::Reflect => {
            let size = |x: T, m: f64| if m > 0.0 { x.abs() } else { x };
            v3(size(p.x, q[4]) * T::of(q[0]), size(p.y, q[5]) * T::of(q[1]), size(p.z, q[6]) * T::of(q[2]))
        }
        DomainOp::Repeat => v3(
            repeat_axis(p.x, [q[0], q[4], q[8], q[12], q[16]].map(T::of)),
            repeat_axis(p.y, [q[1], q[5], q[9], q[13], q[17]].map(T::of)),
            repeat_axis(p.z, [q[2], q[6], q[10], q[14], q[18]].map(T::of)),
        ),
        DomainOp::Polar => {
            let sector = T::of(q[1]);
            // Copies are periodic: the own copy needs no clamp.
            let a = candidate(p.z.atan2(p.x) / sector, T::of(q[2])) * sector;
            let (s, c) = (a.sin(), a.cos());
            v3(c * p.x + s * p.z, p.y, c * p.z - s * p.x)
        }
        DomainOp::Elongate => {
            let slab = |x: T, a: usize| x - x.clamp(T::of(q[a]), T::of(q[4 + a]));
            v3(slab(p.x, 0), slab(p.y, 1), slab(p.z, 2))
        }
        DomainOp::Turn => {
            let along = v3(T::of(q[4]), T::of(q[5]), T::of(q[6]));
            let axis = v3(T::of(q[8]), T::of(q[9]), T::of(q[10]));
            let (s, c) = turn(T::of(q[0]) * along.dot(p));
            // Rodrigues: the part along the axis stays, the rest turns in its plane.
            p * c + axis.cross(p) * s + axis * (axis.dot(p) * (T::ONE - c))
        }
    }
}

/// The sine and cosine of the angle `a`, taken to within half a turn of 0 first, where
/// the kernels' `sin` and `cos` keep their accuracy.
#[inline(always)]
pub(crate) fn turn<T: Real>(a: T) -> (T, T) {
    let tau = T::of(std::f64::consts::TAU);
    let a = a - tau * (a / tau + T::of(0.5)).floor();
    (a.sin(), a.cos())
}

/// The index of a polar repeat's candidate copy, where the point lies at `u` in units of
/// the copies' angle: its own copy, the nearest whole number, plus `delta` towards the
/// side of it that `u` lies on.
#[inline(always)]
fn candidate<T: Real>(u: T, delta: T) -> T {
    let own = (u + T::of(0.5)).floor();
    let side = if u >= own { T::ONE } else { -T::ONE };
    own + delta * side
}

/// One axis of a repeat: `x` less the place of its candidate copy, the copies `spacing`
/// apart at `-half..=half` of it, or without end where `given`, the half, is -1; the
/// candidate `delta` copies from the point's own, the copy whose child's centre (`centre`
/// from the copy's place) is nearest, towards the side of that centre that the point
/// lies on, in a window of offsets `-reach..=reach + 1`. Where
/// that window would pass the grid's end on that side, it turns to the other: the copies
/// of the grid that it held, it still holds (it only lost the one past the end), so it
/// holds the nearest, and each candidate is a copy of its own wherever the grid holds
/// the window (a candidate past both ends is clamped to the grid, a copy twice).
#[inline(always)]
pub(crate) fn repeat_axis<T: Real>(x: T, [spacing, given, delta, reach, centre]: [T; 5]) -> T {
    let endless = given < T::ZERO;
    let half = given.max(T::ZERO);
    // Without end the own copy is the nearest whole number (the largest `f32` either way).
    let big = T::of(f32::MAX as f64);
    let (first, last) = if endless { (-big, big) } else { (T::ZERO, half + half) };
    let u = (x - centre) / spacing + half;
    let own = (u + T::of(0.5)).floor().clamp(first, last);
    let past = |side: T| if side > T::ZERO { own + reach + T::ONE > last } else { own - reach - T::ONE < first };
    let side = if u >= own { T::ONE } else { -T::ONE };
    let side = if past(side) { -side } else { side };
    let j = (own + delta * side).clamp(first, last);
    x - spacing * (j - half)
}
