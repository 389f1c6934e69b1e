//! Settling a contact: the first lattice point where the pixel cone touches a surface,
//! refined to the surface near it. `shaders/refine.wgsl` is the WGSL twin.

// Only the CPU reference runs the march in Rust; the GPU path reads its constants alone.
#![cfg_attr(not(feature = "cpu"), allow(dead_code))]

use super::REFINE_STEPS;
use crate::real::Real;

/// Which end of the bracket the last step of a [`Refine`] replaced. The WGSL side reads
/// the discriminants as `KEPT_*` constants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kept {
    /// No step has replaced an end of the bracket yet.
    None = 0,
    /// The last step replaced `a`, the end outside the surface.
    A = 1,
    /// The last step replaced `b`, the end inside it.
    B = 2,
}

impl Kept {
    /// Every value, with the name of its WGSL constant.
    pub const ALL: [(Kept, &'static str); 3] = [(Kept::None, "KEPT_NONE"), (Kept::A, "KEPT_A"), (Kept::B, "KEPT_B")];
}

/// The refinement of a contact, the first lattice point within the pixel-cone tolerance
/// of a surface: two points `(t, d)` on the ray, `a` before `b`, the point of smallest
/// |d| so far, and the evaluations left.
///
/// The ray may cross that surface or pass it within the cone. [`REFINE_STEPS`]
/// evaluations look for the surface from the contact: a sphere step, then a forward
/// secant, then Illinois regula falsi once a sign change brackets it; a contact that is
/// already inside starts with the march's last two points as its bracket. The depth is
/// the point of smallest |d| where it is outside, else the bracket's estimate of the
/// crossing, so that it is never beyond the surface. If none lies on or beyond it, the
/// ray passes the surface within the cone, and the depth is the contact.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Refine<T> {
    a: (T, T),
    b: (T, T),
    best: (T, T),
    left: u32,
    kept: Kept,
    /// Where the refinement began.
    contact: T,
}

/// What a refinement step decided.
pub(crate) enum Settled<T> {
    /// A hit, at this depth.
    Hit(T),
    /// Not yet: evaluate at [`Refine::next`].
    Next,
}

impl<T: Real> Refine<T> {
    /// From the contact `b` and the march's point `a` before it.
    pub fn new(a: (T, T), b: (T, T)) -> Self {
        let a = if b.1 < T::ZERO { a } else { b };
        Refine { a, b, best: b, left: REFINE_STEPS, kept: Kept::None, contact: b.0 }
    }

    fn bracketed(&self) -> bool {
        self.a.1 > T::ZERO && self.b.1 < T::ZERO
    }

    /// The next point: regula falsi inside a bracket, else the forward secant through
    /// `a` and `b`, at most to `t1` (a sphere step where they give no slope). A secant
    /// that runs off a curved surface only costs an evaluation.
    pub fn next(&self, t1: T) -> T {
        let ((ta, da), (tb, db)) = (self.a, self.b);
        if self.bracketed() {
            ta + da * (tb - ta) / (da - db)
        } else if da > db && tb > ta {
            tb + (db * (tb - ta) / (da - db)).min(t1 - tb)
        } else {
            tb + db
        }
    }

    /// The depth of the hit so far: the bracket's estimate of the crossing where one is
    /// open and the point of smallest |d| is inside, else that point.
    pub fn depth(&self) -> T {
        if self.best.1 < T::ZERO && self.bracketed() { self.next(T::INFINITY) } else { self.best.0 }
    }

    /// Takes the distance `d` at `t`, the point [`Refine::next`] gave; `tiny` is the
    /// distance that counts as on the surface.
    pub fn step(&mut self, t: T, d: T, tiny: T) -> Settled<T> {
        if d.abs() < self.best.1.abs() {
            self.best = (t, d);
        }
        if self.bracketed() {
            // Illinois: an end kept twice in a row has its value halved, so that both
            // ends close in on the crossing.
            let side = if d > T::ZERO { Kept::A } else { Kept::B };
            if side == self.kept {
                match side {
                    Kept::A => self.b.1 = self.b.1 * T::of(0.5),
                    _ => self.a.1 = self.a.1 * T::of(0.5),
                }
            }
            self.kept = side;
            match side {
                Kept::A => self.a = (t, d),
                _ => self.b = (t, d),
            }
        } else {
            (self.a, self.b) = (self.b, (t, d));
        }
        self.left -= 1;
        if d.abs() <= tiny || (self.left == 0 && self.bracketed()) {
            return Settled::Hit(self.depth());
        }
        if self.left == 0 {
            return Settled::Hit(self.contact);
        }
        Settled::Next
    }
}
