//! Shading a hit: the normal from four taps, soft shadows, the lighting model and the sRGB
//! transfer. `shaders/shade.wgsl` is the WGSL twin.

use super::pixel::{Tracer, Work};
use super::value::Sample;
use crate::march::SHADOW_CLEAR;
use crate::real::{Real, V3, from_vec3, v3};

impl<T: Real> Tracer<'_, T> {
    /// The tetrahedral four-tap gradient, normalised, its instructions counted in `work`.
    pub fn normal(&self, p: V3<T>, h: T, stack: &mut Vec<T>, hint: &mut usize, work: &mut Work) -> V3<T> {
        let (one, m) = (T::ONE, -T::ONE);
        let taps = [v3(one, m, m), v3(m, m, one), v3(m, one, m), v3(one, one, one)];
        let mut g = V3::splat(T::ZERO);
        for k in taps {
            g = g + k * self.dist(p + k * h, T::INFINITY, stack, hint, work);
        }
        g.normalize_or_zero()
    }

    /// The shaded colour of the hit at `p` with normal `n` and sample `s`, seen along
    /// `dir`; `h` is the normal tap, and shadow rays start `2 h` off the surface. Their
    /// steps and instructions are counted in `work`.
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
        work: &mut Work,
    ) -> V3<T> {
        let l = self.lighting;
        let half = T::of(0.5);
        let sky = |dir: V3<T>| half + half * dir.y;
        let v = -dir;
        let rough = s.roughness.max(T::of(0.02));
        let shininess = T::of(2.0) / (rough * rough * rough * rough) - T::of(2.0);
        let f0 = V3::splat(T::of(0.04)) + (s.albedo - V3::splat(T::of(0.04))) * s.metalness;
        let diffuse = s.albedo * (T::ONE - s.metalness);
        // The sky's light: diffuse over the hemisphere about `n`, and specular from about
        // the reflection, blurred towards `n` with the roughness (Schlick's Fresnel).
        let r = dir - n * (T::of(2.0) * dir.dot(n));
        let blurred = (r + (n - r) * rough).normalize_or_zero();
        let g = T::ONE - n.dot(v).max(T::ZERO);
        let grazing = g * g * g * g * g;
        let schlick = |f: T| f + ((T::ONE - rough).max(f) - f) * grazing;
        let fresnel = v3(schlick(f0.x), schlick(f0.y), schlick(f0.z));
        let ao = self.ambient_occlusion(p, n, stack, hint, work);
        let mut c = from_vec3(l.ambient).mul_v(diffuse * sky(n) + fresnel * sky(blurred)) * ao;
        let origin = p + n * (h * T::of(2.0));
        for &(ld, color, shadows) in &self.lights {
            let ndl = n.dot(ld);
            if ndl <= T::ZERO {
                continue;
            }
            let shadow = if shadows && self.setup.settings.shadow_steps > 0 {
                self.soft_shadow(origin, ld, h, stack, hint, work)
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

    /// The share of the sky that reaches `p`, of normal `n`, by `ao_samples` samples
    /// along the normal to `ao_reach`: one less the mean over them of how far each
    /// sample's value falls short of its height, relative to it (`docs/architecture.md`,
    /// Ambient occlusion); 1 without samples.
    fn ambient_occlusion(&self, p: V3<T>, n: V3<T>, stack: &mut Vec<T>, hint: &mut usize, work: &mut Work) -> T {
        let samples = self.setup.settings.ao_samples;
        if samples == 0 {
            return T::ONE;
        }
        let step = T::of(self.lighting.ao_reach as f64) / T::of(samples as f64);
        let mut occluded = T::ZERO;
        for i in 1..=samples {
            let h = step * T::of(i as f64);
            let d = self.dist(p + n * h, T::INFINITY, stack, hint, work);
            occluded = occluded + (T::ONE - d / h).clamp(T::ZERO, T::ONE);
        }
        T::ONE - occluded / T::of(samples as f64)
    }

    /// Quilez's soft shadow, with his estimate of the closest approach between steps:
    /// the smallest `hardness * e / (t - y)` along the ray to the light, where each step's
    /// ball (of radius its value, empty of surface) and the last one's meet in a circle
    /// of radius `e` about the ray, `y` back from the step (`docs/architecture.md`,
    /// Soft shadows).
    ///
    /// Steps are at least `t * 0.01 / hardness`, so a step can only skip past a surface
    /// once `res` is below 0.01: the result cannot flip between lit and dark through
    /// tunnelling, whatever the rounding. A step takes an object's bounds, or its leaf
    /// cell's bound, for its value where they are [`SHADOW_CLEAR`]` * t / hardness` clear
    /// (`eval_staged`).
    #[allow(clippy::too_many_arguments)]
    fn soft_shadow(&self, o: V3<T>, l: V3<T>, tmin: T, stack: &mut Vec<T>, hint: &mut usize, work: &mut Work) -> T {
        let Some((_, tmax)) = self.clip(o, l) else { return T::ONE };
        let hardness = T::of(self.lighting.shadow_hardness as f64);
        let floor = T::of(0.01) / hardness;
        let clear = T::of(SHADOW_CLEAR) / hardness;
        let mut res = T::ONE;
        let (mut t, mut last) = (tmin, None);
        for _ in 0..self.setup.settings.shadow_steps {
            let d = self.dist(o + l * t, clear * t, stack, hint, work);
            work.steps += 1;
            let (e, y) = closest_approach(last, d);
            res = res.min(hardness * e / (t - y));
            if res < T::ZERO {
                break;
            }
            let step = d.max(t * floor);
            last = Some((d, step));
            t = t + step;
            if t > tmax {
                break;
            }
        }
        let r = res.clamp(T::ZERO, T::ONE);
        r * r * (T::of(3.0) - T::of(2.0) * r)
    }
}

/// Where a soft shadow's ray passes closest to the surface between its last step and
/// this one, as far as their values show: the radius `e` of the circle where the ball
/// of this step's value `d` meets the last one's (of value and step length `last`), and
/// how far `y` it lies back along the ray. Both balls hold no surface, so the surface
/// lies at least `e` from the ray there. Where there was no last step, or the balls do
/// not meet (a step longer than both values, past the floor), it is this step's own: `(d, 0)`.
fn closest_approach<T: Real>(last: Option<(T, T)>, d: T) -> (T, T) {
    match last {
        Some((v, a)) if d > T::ZERO && a <= v + d => {
            let y = (d * d - v * v + a * a) / (a + a);
            if y < T::ZERO || y > a.min(d) {
                return (d, T::ZERO);
            }
            ((d * d - y * y).max(T::ZERO).sqrt(), y)
        }
        _ => (d, T::ZERO),
    }
}

/// The sRGB transfer function, as `rgba8unorm` storage rounds it.
///
/// It looks the code up among the 255 linear values where the transfer function's
/// rounded output steps up, found once from the function itself, so that a frame pays
/// no power function per channel.
pub fn encode_srgb(linear: f64) -> u8 {
    static STEPS: std::sync::OnceLock<[f64; 255]> = std::sync::OnceLock::new();
    let steps = STEPS.get_or_init(|| std::array::from_fn(|k| first_reaching(k as u8 + 1)));
    steps.partition_point(|&s| s <= linear) as u8
}

/// [`encode_srgb`] by its formula.
fn srgb_formula(linear: f64) -> u8 {
    let c = linear.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5).floor() as u8
}

/// The smallest linear value in `[0, 1]` that the formula encodes as `code` or more,
/// by bisection over the bit patterns of the non-negative `f64`s, which order as the
/// values do.
fn first_reaching(code: u8) -> f64 {
    let (mut below, mut at) = (0u64, 1f64.to_bits());
    while at - below > 1 {
        let mid = below + (at - below) / 2;
        if srgb_formula(f64::from_bits(mid)) >= code { at = mid } else { below = mid }
    }
    f64::from_bits(at)
}

#[cfg(test)]
mod tests {
    use super::{SHADOW_CLEAR, closest_approach, encode_srgb, srgb_formula};

    /// A shadow step whose value, and the last step's, are at least
    /// [`SHADOW_CLEAR`]` * t / hardness` (a cell bound that stands for the value, or the
    /// exact value of a lit ray, at least `2 / sqrt(3) * 1.02` of it), rates the light at
    /// 1 or more: the bound shadows nothing the exact value leaves lit. The last step is
    /// its value long (the floor, `0.01 t / hardness`, is shorter). Over hardnesses,
    /// distances and values from the least allowed (where the rating is least) up.
    #[test]
    fn a_clear_step_leaves_the_light_unshadowed() {
        let shares = [1.0, 1.001, 1.01, 1.1, 1.5, 2.0, 4.0, 20.0];
        for hardness in [1.0, 2.0, 4.0, 12.0, 16.0, 64.0, 1024.0] {
            let clear = SHADOW_CLEAR / hardness;
            for t_last in [1e-3, 0.1, 1.0, 10.0] {
                for (v_share, d_share) in shares.iter().flat_map(|&v| shares.map(|d| (v, d))) {
                    let v = clear * t_last * v_share;
                    let t = t_last + v;
                    let d = clear * t * d_share;
                    let (e, y) = closest_approach(Some((v, v)), d);
                    let rating = hardness * e / (t - y);
                    assert!(rating >= 1.0, "rated {rating} at hardness {hardness}: v {v}, d {d}, t {t}");
                }
            }
        }
    }

    /// The table gives the formula's code everywhere: on both sides of every step, at
    /// every 4096th `f32` in `[0, 1]` (the values a frame's colours take), and outside
    /// the range.
    #[test]
    fn the_srgb_table_encodes_as_the_formula_does() {
        let steps: Vec<f64> = (1..=255u8).map(super::first_reaching).collect();
        for s in steps {
            let (before, after) = (f64::from_bits(s.to_bits() - 1), f64::from_bits(s.to_bits() + 1));
            for x in [before, s, after] {
                assert_eq!(encode_srgb(x), srgb_formula(x), "at {x:e}");
            }
        }
        for bits in (0..=1f32.to_bits()).step_by(4096) {
            let x = f32::from_bits(bits) as f64;
            assert_eq!(encode_srgb(x), srgb_formula(x), "at {x:e}");
        }
        for x in [-1.0, -0.0, 1.5, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            assert_eq!(encode_srgb(x), srgb_formula(x), "at {x:e}");
        }
    }
}
