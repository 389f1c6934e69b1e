//! Shading a hit: the normal from four taps, soft shadows, the lighting model and the sRGB
//! transfer. `shaders/shade.wgsl` is the WGSL twin.

use super::pixel::Tracer;
use super::value::Sample;
use crate::real::{Real, V3, v3};

impl<T: Real> Tracer<'_, T> {
    /// The tetrahedral four-tap gradient, normalised.
    pub fn normal(&self, p: V3<T>, h: T, stack: &mut Vec<T>, hint: &mut usize) -> V3<T> {
        let (one, m) = (T::ONE, -T::ONE);
        let taps = [v3(one, m, m), v3(m, m, one), v3(m, one, m), v3(one, one, one)];
        let mut g = V3::splat(T::ZERO);
        for k in taps {
            g = g + k * self.dist(p + k * h, stack, hint);
        }
        g.normalize_or_zero()
    }

    /// The shaded colour of the hit at `p` with normal `n` and sample `s`, seen along
    /// `dir`; `h` is the normal tap, and shadow rays start `2 h` off the surface.
    #[allow(clippy::too_many_arguments)]
    pub fn shade(
        &self,
        p: V3<T>,
        n: V3<T>,
        dir: V3<T>,
        s: &Sample<T>,
        h: T,
        stack: &mut Vec<T>,
        hint: &mut usize,
    ) -> V3<T> {
        let l = self.lighting;
        let half = T::of(0.5);
        let sky = half + half * n.y;
        let mut c = lighting_vec(l.ambient).mul_v(s.albedo) * sky;
        let v = -dir;
        let rough = s.roughness.max(T::of(0.02));
        let shininess = T::of(2.0) / (rough * rough * rough * rough) - T::of(2.0);
        let f0 = V3::splat(T::of(0.04)) + (s.albedo - V3::splat(T::of(0.04))) * s.metalness;
        let diffuse = s.albedo * (T::ONE - s.metalness);
        let origin = p + n * (h * T::of(2.0));
        for &(ld, color, shadows) in &self.lights {
            let ndl = n.dot(ld);
            if ndl <= T::ZERO {
                continue;
            }
            let shadow = if shadows && self.setup.settings.shadow_steps > 0 {
                self.soft_shadow(origin, ld, h, stack, hint)
            } else {
                T::ONE
            };
            let hv = (ld + v).normalize_or_zero();
            let ndh = n.dot(hv).max(T::ZERO);
            let spec = f0 * ((shininess + T::of(8.0)) / T::of(8.0) * ndh.powf(shininess));
            c = c + color.mul_v(diffuse + spec) * (ndl * shadow);
        }
        c
    }

    /// Quilez's soft shadow: the smallest `hardness * d / t` along the ray to the light.
    ///
    /// Steps are at least `t * 0.01 / hardness`, so a step can only skip past a surface
    /// once `res` is below 0.01: the result cannot flip between lit and dark through
    /// tunnelling, whatever the rounding.
    fn soft_shadow(&self, o: V3<T>, l: V3<T>, tmin: T, stack: &mut Vec<T>, hint: &mut usize) -> T {
        let Some((_, tmax)) = self.clip(o, l) else { return T::ONE };
        let hardness = T::of(self.lighting.shadow_hardness as f64);
        let floor = T::of(0.01) / hardness;
        let mut res = T::ONE;
        let mut t = tmin;
        for _ in 0..self.setup.settings.shadow_steps {
            let d = self.dist(o + l * t, stack, hint);
            res = res.min(hardness * d / t);
            if res < T::ZERO {
                break;
            }
            t = t + d.max(t * floor);
            if t > tmax {
                break;
            }
        }
        let r = res.clamp(T::ZERO, T::ONE);
        r * r * (T::of(3.0) - T::of(2.0) * r)
    }
}

/// A colour or direction of the lighting, in precision `T`.
pub(super) fn lighting_vec<T: Real>(v: glam::Vec3) -> V3<T> {
    v3(T::of(v.x as f64), T::of(v.y as f64), T::of(v.z as f64))
}

/// The sRGB transfer function, as `rgba8unorm` storage rounds it.
pub fn encode_srgb(linear: f64) -> u8 {
    let c = linear.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5).floor() as u8
}
