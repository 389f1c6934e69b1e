//! What travels on the interpreter's stack: a bare distance, or a [`Sample`] of the
//! distance with its material. `shaders/value.wgsl` is the WGSL twin.

use crate::compile::Tape;
use crate::real::{Real, V3, v3};

/// What the stack carries: a bare distance or a [`Sample`].
pub trait StackValue<T: Real>: Copy {
    /// The value a primitive pushes.
    fn leaf(tape: &Tape, material: u32, dist: T) -> Self;
    /// The combination a blend pushes, given its distance and the weight of `a`.
    fn blend(a: Self, b: Self, dist: T, weight_a: T) -> Self;
    /// The value a modifier pushes over `self`: its distance `dist`, and the rest as it is.
    fn modified(self, dist: T) -> Self;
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
    fn modified(self, dist: T) -> Self {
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
    fn modified(self, dist: T) -> Self {
        Sample { dist, ..self }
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
