//! The canonical point moves of the modifiers that move points (mirror, repeat, polar
//! repeat, elongation, and the turn of a twist or a bend), generic over precision. `shaders/domains.wgsl` is a line-for-line
//! translation, held to this file function by function by `tests/suite/functions.rs`.

use crate::real::{Real, V3, v3};

/// The domains' one list: each step of a point's way to a primitive's frame that is not a
/// similarity. Its order is the codes' that the kernel's prelude names `DOMAIN_REFLECT`
/// and so on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum DomainOp {
    /// One mirror image: each component times `q[0..3]`, each 1 or -1.
    Reflect,
    /// A point into the frame of one candidate copy of a grid: along each axis, with the
    /// spacing `q[0..3]` (1 where the axis does not repeat), half the count less one
    /// `q[4..7]` (-1 for copies without end), and the candidate's offset from the point's
    /// own copy `q[8..11]`, towards the side of that copy the point lies on.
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
        DomainOp::Reflect => v3(p.x * T::of(q[0]), p.y * T::of(q[1]), p.z * T::of(q[2])),
        DomainOp::Repeat => v3(
            repeat_axis(p.x, T::of(q[0]), T::of(q[4]), T::of(q[8])),
            repeat_axis(p.y, T::of(q[1]), T::of(q[5]), T::of(q[9])),
            repeat_axis(p.z, T::of(q[2]), T::of(q[6]), T::of(q[10])),
        ),
        DomainOp::Polar => {
            let sector = T::of(q[1]);
            // Copies are periodic: the own copy needs no clamp.
            let a = candidate(p.z.atan2(p.x) / sector, T::of(q[2]), -T::INFINITY, T::INFINITY) * sector;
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

/// The index of a candidate copy, where the point lies at `u` in units of the copies'
/// spacing: its own copy, the nearest whole number within `first..=last`, plus `delta`
/// towards the side of it that `u` lies on.
#[inline(always)]
fn candidate<T: Real>(u: T, delta: T, first: T, last: T) -> T {
    let own = (u + T::of(0.5)).floor().clamp(first, last);
    let side = if u >= own { T::ONE } else { -T::ONE };
    own + delta * side
}

/// One axis of a repeat: `x` less the place of the candidate copy, the copies `spacing`
/// apart at `-half..=half` of it, or without end where `given`, the half, is -1.
#[inline(always)]
fn repeat_axis<T: Real>(x: T, spacing: T, given: T, delta: T) -> T {
    let endless = given < T::ZERO;
    let half = given.max(T::ZERO);
    // Without end the own copy is the nearest whole number (the largest `f32` either way).
    let big = T::of(f32::MAX as f64);
    let (first, last) = if endless { (-big, big) } else { (T::ZERO, half + half) };
    let j = candidate(x / spacing + half, delta, first, last).clamp(first, last);
    x - spacing * (j - half)
}
