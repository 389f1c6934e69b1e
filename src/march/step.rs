//! How far a step goes: the lattice of points where the march looks for hits, the plain
//! step to the first lattice point past a point's cone, and the over-relaxation factor
//! of a long step.
//! `shaders/step.wgsl` is the WGSL twin.

// Only the CPU reference runs the march in Rust; the GPU path reads its constants alone.
#![cfg_attr(not(feature = "cpu"), allow(dead_code))]

use super::{LATTICE, LATTICE_RANGE, RELAX_SAFETY};
use crate::real::Real;

/// The points on a ray where the march looks for hits: spaced [`LATTICE`] times the hit
/// tolerance `cone * t + flat`, so at `(1 + LATTICE * cone)^i - flat / cone` for integer
/// `i` (at `i * LATTICE * flat` when `cone` is 0), whatever the march did before.
///
/// The march visits every lattice point that the cones of its earlier points do not
/// clear, so every march of a ray, culled or not, finds the same first lattice point
/// where the pixel cone touches a surface, whatever its steps were before.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lattice<T> {
    /// The hit tolerance per unit distance (the pixel cone).
    pub cone: T,
    /// The constant hit tolerance (an orthographic pixel).
    pub flat: T,
    /// `log2(1 + LATTICE * cone)` if `cone > 0`, else the spacing.
    pub step: T,
    /// `1 / step`: an orthographic view's index of `t` is `t * inv_step`, within one of
    /// `t / step`, which is all [`Self::next`] needs.
    pub inv_step: T,
}

impl<T: Real> Lattice<T> {
    pub fn new(cone: T, flat: T) -> Self {
        let step = if cone > T::ZERO { (T::ONE + T::of(LATTICE) * cone).log2() } else { T::of(LATTICE) * flat };
        Lattice { cone, flat, step, inv_step: T::ONE / step }
    }

    /// The hit tolerance at distance `t`.
    pub fn tolerance(&self, t: T) -> T {
        self.cone * t + self.flat
    }

    /// Lattice point `i`.
    fn at(&self, i: i64) -> T {
        if self.cone > T::ZERO { self.geometric_at(i) } else { T::of_i64(i) * self.step }
    }

    /// Lattice point `i` of a perspective view. Kept out of line: inlined, the compiler
    /// computes `exp2` on both sides of the branch, and an orthographic march pays for it.
    #[inline(never)]
    fn geometric_at(&self, i: i64) -> T {
        (T::of_i64(i) * self.step).exp2() - self.flat / self.cone
    }

    /// The plain step from `t`, where `d` less the tolerance is `g`: past the end of the
    /// point's cone, `t + g / (1 + cone)`, to the first lattice point after it, the first
    /// point the cone leaves unseen. Where the cone ends at a surface, that point is the
    /// contact, one evaluation sooner than from the cone's end.
    pub fn plain_step(&self, t: T, g: T) -> T {
        // An orthographic view's cone is 0, where the quotient is `g` itself: its march
        // skips the division, whose latency is on the path from one step to the next.
        let past = if self.cone == T::ZERO { g } else { g / (T::ONE + self.cone) };
        self.next(t + past)
    }

    /// The index of `t` on a perspective view's lattice, out of line as
    /// [`Self::geometric_at`] is.
    #[inline(never)]
    fn geometric_index(&self, t: T) -> T {
        (t + self.flat / self.cone).max(T::of(1e-30)).log2() / self.step
    }

    /// The first lattice point after `t`; `t` itself past [`LATTICE_RANGE`] points from
    /// the first, or where it is not a number.
    fn next(&self, t: T) -> T {
        let x = if self.cone > T::ZERO { self.geometric_index(t) } else { t * self.inv_step };
        if !x.is_finite() || x.abs() >= T::of(LATTICE_RANGE) {
            return t;
        }
        // Rounding leaves `x` within one of the index of the last point at or before `t`
        // (points within 1e-30 of the eye share the first one). Its floor, without the
        // library call that `floor` is on the baseline x86-64 target:
        let i = x.trunc_i64();
        let i = if T::of_i64(i) > x { i - 1 } else { i };
        let (before, after) = (self.at(i), self.at(i + 1));
        if after <= t {
            self.at(i + 2)
        } else if before > t {
            before
        } else {
            after
        }
    }
}

/// The over-relaxation factor of the next step, from the `slope` of `d` along the ray
/// between the last two points (1 when heading straight at a plane, 0 when parallel to
/// it), at most `omega`.
///
/// Were the surface a plane, the step `2 d / (1 + slope)` would put the next unbounding
/// sphere just touching this one (Bálint and Valasek 2018); [`RELAX_SAFETY`] of the excess
/// over a plain step leaves room for curvature. Grazing rays, whose `d` barely falls,
/// take long steps; rays heading at a surface take plain ones, which is where a fixed
/// factor overshoots. With `omega = 1` every step is plain.
pub(crate) fn relaxation<T: Real>(omega: T, slope: T) -> T {
    let planar = (T::ONE - slope) / (T::ONE + slope.max(T::of(-0.5)));
    (T::ONE + T::of(RELAX_SAFETY as f64) * planar).clamp(T::ONE, omega)
}

#[cfg(test)]
mod tests {
    use super::{LATTICE_RANGE, Lattice};

    /// Past the lattice's range, and from an infinite step, the plain step goes to its
    /// cone's end: the index after next would overflow.
    #[test]
    fn steps_past_the_lattice_s_range_go_to_the_cone_s_end() {
        for lattice in [Lattice::<f64>::new(0.0, 1e-3), Lattice::<f64>::new(1e-3, 0.0)] {
            assert_eq!(lattice.plain_step(0.0, f64::INFINITY), f64::INFINITY);
        }
        let flat = Lattice::<f64>::new(0.0, 1e-3);
        let far = 2.0 * LATTICE_RANGE * flat.step;
        assert_eq!(flat.plain_step(far, 1.0), far + 1.0);
        // Inside the range the step still lands on a lattice point, past the cone's end.
        let t = flat.plain_step(0.5, 0.2505);
        assert!(t > 0.7505 && t - 0.7505 <= flat.step, "{t}");
        assert!(((t / flat.step).round() * flat.step - t).abs() < 1e-12, "{t} is no lattice point");
    }
}
