//! The scalar and small-vector types that the march's definition and the CPU reference are
//! generic over.
//!
//! Every distance function and every step rule is written once, against [`Real`], and runs
//! in `f32` (to mirror the GPU) and in `f64` (the oracle).

// Only the CPU reference runs the march in Rust; the GPU path reads its constants alone.
#![cfg_attr(not(feature = "cpu"), allow(dead_code))]

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A floating-point scalar: `f32` or `f64`.
pub trait Real:
    Copy
    + PartialOrd
    + Send
    + Sync
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Zero.
    const ZERO: Self;
    /// One.
    const ONE: Self;
    /// Positive infinity.
    const INFINITY: Self;
    /// Converts from `f64`, rounding to nearest.
    fn of(v: f64) -> Self;
    /// Widens to `f64`.
    fn f64(self) -> f64;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// The largest integer at most `self` (WGSL `floor`).
    fn floor(self) -> Self;
    /// The angle of `(x, self)` from the x axis, in `(-pi, pi]` (WGSL `atan2(self, x)`).
    fn atan2(self, x: Self) -> Self;
    /// Base-2 exponential.
    fn exp2(self) -> Self;
    /// Base-2 logarithm.
    fn log2(self) -> Self;
    /// `self` raised to `e`.
    fn powf(self, e: Self) -> Self;
    /// Whether the value is neither infinite nor NaN.
    fn is_finite(self) -> bool;
    /// Rounds towards zero to an integer, saturating; as `self.f64() as i64`.
    fn trunc_i64(self) -> i64;
    /// Converts from an integer, rounding to nearest; as `Self::of(i as f64)` below
    /// `2^53`.
    fn of_i64(i: i64) -> Self;
    /// The smaller of two values (WGSL `min`).
    fn min(self, o: Self) -> Self {
        if o < self { o } else { self }
    }
    /// The larger of two values (WGSL `max`).
    fn max(self, o: Self) -> Self {
        if o > self { o } else { self }
    }
    /// Clamps into `[lo, hi]` (WGSL `clamp`).
    fn clamp(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
    /// WGSL `sign`: -1, 0 or 1.
    fn sign(self) -> Self {
        if self > Self::ZERO {
            Self::ONE
        } else if self < Self::ZERO {
            -Self::ONE
        } else {
            Self::ZERO
        }
    }
}

macro_rules! impl_real {
    ($t:ty) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const INFINITY: Self = <$t>::INFINITY;
            fn of(v: f64) -> Self {
                v as $t
            }
            fn f64(self) -> f64 {
                self as f64
            }
            fn trunc_i64(self) -> i64 {
                self as i64
            }
            fn of_i64(i: i64) -> Self {
                i as $t
            }
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            fn sin(self) -> Self {
                <$t>::sin(self)
            }
            fn cos(self) -> Self {
                <$t>::cos(self)
            }
            fn floor(self) -> Self {
                <$t>::floor(self)
            }
            fn atan2(self, x: Self) -> Self {
                <$t>::atan2(self, x)
            }
            fn exp2(self) -> Self {
                <$t>::exp2(self)
            }
            fn log2(self) -> Self {
                <$t>::log2(self)
            }
            fn powf(self, e: Self) -> Self {
                <$t>::powf(self, e)
            }
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
        }
    };
}
impl_real!(f32);
impl_real!(f64);

/// A 2-vector of [`Real`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V2<T> {
    /// First component.
    pub x: T,
    /// Second component.
    pub y: T,
}

/// A 3-vector of [`Real`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<T> {
    /// First component.
    pub x: T,
    /// Second component.
    pub y: T,
    /// Third component.
    pub z: T,
}

/// Builds a [`V2`].
pub fn v2<T>(x: T, y: T) -> V2<T> {
    V2 { x, y }
}

/// Builds a [`V3`].
pub fn v3<T>(x: T, y: T, z: T) -> V3<T> {
    V3 { x, y, z }
}

impl From<glam::Vec3> for V3<f32> {
    fn from(v: glam::Vec3) -> Self {
        v3(v.x, v.y, v.z)
    }
}

impl From<glam::DVec3> for V3<f64> {
    fn from(v: glam::DVec3) -> Self {
        v3(v.x, v.y, v.z)
    }
}

/// A `glam` vector (a colour or direction of the lighting) in precision `T`.
pub(crate) fn from_vec3<T: Real>(v: glam::Vec3) -> V3<T> {
    v3(T::of(v.x as f64), T::of(v.y as f64), T::of(v.z as f64))
}

macro_rules! vec_ops {
    ($v:ident { $($f:ident),+ }) => {
        impl<T: Real> Add for $v<T> {
            type Output = Self;
            fn add(self, o: Self) -> Self {
                $v { $($f: self.$f + o.$f),+ }
            }
        }
        impl<T: Real> Sub for $v<T> {
            type Output = Self;
            fn sub(self, o: Self) -> Self {
                $v { $($f: self.$f - o.$f),+ }
            }
        }
        impl<T: Real> Mul<T> for $v<T> {
            type Output = Self;
            fn mul(self, s: T) -> Self {
                $v { $($f: self.$f * s),+ }
            }
        }
        impl<T: Real> Neg for $v<T> {
            type Output = Self;
            fn neg(self) -> Self {
                $v { $($f: -self.$f),+ }
            }
        }
        #[cfg_attr(not(feature = "internals"), allow(dead_code, reason = "`V2`'s, which the tests use through the internals feature"))]
        impl<T: Real> $v<T> {
            /// Every component set to `s`.
            pub fn splat(s: T) -> Self {
                $v { $($f: s),+ }
            }
            /// Dot product.
            pub fn dot(self, o: Self) -> T {
                T::ZERO $(+ self.$f * o.$f)+
            }
            /// Euclidean length.
            pub fn length(self) -> T {
                self.dot(self).sqrt()
            }
            /// Component-wise absolute value.
            pub fn abs(self) -> Self {
                $v { $($f: self.$f.abs()),+ }
            }
            /// Component-wise maximum with a scalar.
            pub fn max_s(self, s: T) -> Self {
                $v { $($f: self.$f.max(s)),+ }
            }
            /// Component-wise product.
            pub fn mul_v(self, o: Self) -> Self {
                $v { $($f: self.$f * o.$f),+ }
            }
            /// Component-wise quotient.
            pub fn div_v(self, o: Self) -> Self {
                $v { $($f: self.$f / o.$f),+ }
            }
            /// Converts each component to another precision.
            pub fn cast<U: Real>(self) -> $v<U> {
                $v { $($f: U::of(self.$f.f64())),+ }
            }
        }
    };
}
vec_ops!(V2 { x, y });
vec_ops!(V3 { x, y, z });

impl<T: Real> V3<T> {
    /// The largest component.
    pub fn max_elem(self) -> T {
        self.x.max(self.y).max(self.z)
    }
    /// The smallest component.
    pub fn min_elem(self) -> T {
        self.x.min(self.y).min(self.z)
    }
    /// Cross product.
    pub fn cross(self, o: Self) -> Self {
        v3(self.y * o.z - self.z * o.y, self.z * o.x - self.x * o.z, self.x * o.y - self.y * o.x)
    }
    /// Unit vector, or zero where the length is zero (WGSL code does the same).
    pub fn normalize_or_zero(self) -> Self {
        let l = self.length();
        if l > T::ZERO { self * (T::ONE / l) } else { Self::splat(T::ZERO) }
    }
}
