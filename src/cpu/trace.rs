//! The reference sphere tracer and shader, parallel over rows with rayon.
//!
//! `shaders/trace.wgsl` follows this file step for step.

use std::time::Instant;

use rayon::prelude::*;

use super::eval::{Sample, StackValue, eval, eval_culled, eval_listed};
use super::real::{Real, V3, v3};
use crate::Result;
use crate::compile::{Tape, TileLists};
use crate::frame::{Frame, RenderStats};
use crate::scene::{Camera, Lighting, RenderSettings};

/// Evaluations spent settling a candidate hit (see `Context::march`), counted as steps.
pub const REFINE_STEPS: u32 = 4;

/// The smallest normal tap, as a fraction of the scene's
/// [`Tape::length_scale`](crate::compile::Tape::length_scale): a floor for a hit at the
/// eye (inside a solid), where the pixel cone has no width, that scales with the scene.
pub const TAP_FLOOR: f64 = 1e-6;

/// The fraction of the planar-surface step that each over-relaxed step takes (`relaxation`).
pub const RELAX_SAFETY: f32 = 0.9;

/// The over-relaxation factor of the next step, from the `slope` of `d` along the ray
/// between the last two points (1 when heading straight at a plane, 0 when parallel to
/// it), at most `omega`.
///
/// Were the surface a plane, the step `2 d / (1 + slope)` would put the next unbounding
/// sphere just touching this one (Bálint and Valasek 2018); [`RELAX_SAFETY`] of the excess
/// over a plain step leaves room for curvature. Grazing rays, whose `d` barely falls,
/// take long steps; rays heading at a surface take plain ones, which is where a fixed
/// factor overshoots. With `omega = 1` every step is plain.
fn relaxation<T: Real>(omega: T, slope: T) -> T {
    let planar = (T::ONE - slope) / (T::ONE + slope.max(T::of(-0.5)));
    (T::ONE + T::of(RELAX_SAFETY as f64) * planar).clamp(T::ONE, omega)
}

/// The refinement of a contact, the first [`Lattice`] point within the pixel-cone
/// tolerance of a surface: two points `(t, d)` on the ray, `a` before `b`, the point of
/// smallest |d| so far, and the evaluations left. `shaders/trace.wgsl` follows it step
/// for step.
///
/// The ray may cross that surface or pass it within the cone. [`REFINE_STEPS`]
/// evaluations look for the surface from the contact: a sphere step, then a forward
/// secant, then Illinois regula falsi once a sign change brackets it; a contact that is
/// already inside starts with the march's last two points as its bracket. The depth is
/// the point of smallest |d| where it is outside, else the bracket's estimate of the
/// crossing, so that it is never beyond the surface. If none lies on or beyond it, the
/// ray passes the surface within the cone, and the depth is the contact.
#[derive(Clone, Copy)]
struct Refine<T> {
    a: (T, T),
    b: (T, T),
    best: (T, T),
    left: u32,
    /// Which end of the bracket the last step replaced: 1 for `a`, 2 for `b`, 0 none.
    kept: u32,
    /// Where the refinement began.
    contact: T,
}

impl<T: Real> Refine<T> {
    /// From the contact `b` and the march's point `a` before it.
    fn new(a: (T, T), b: (T, T)) -> Self {
        let a = if b.1 < T::ZERO { a } else { b };
        Refine { a, b, best: b, left: REFINE_STEPS, kept: 0, contact: b.0 }
    }

    fn bracketed(&self) -> bool {
        self.a.1 > T::ZERO && self.b.1 < T::ZERO
    }

    /// The next point: regula falsi inside a bracket, else the forward secant through
    /// `a` and `b`, at most to `t1` (a sphere step where they give no slope). A secant
    /// that runs off a curved surface only costs an evaluation.
    fn next(&self, t1: T) -> T {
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
    fn depth(&self) -> T {
        if self.best.1 < T::ZERO && self.bracketed() { self.next(T::INFINITY) } else { self.best.0 }
    }

    /// Takes the distance `d` at `t`, the point `next` gave.
    fn step(&mut self, t: T, d: T, tiny: T) -> Settled<T> {
        if d.abs() < self.best.1.abs() {
            self.best = (t, d);
        }
        if self.bracketed() {
            // Illinois: an end kept twice in a row has its value halved, so that both
            // ends close in on the crossing.
            let side = if d > T::ZERO { 1 } else { 2 };
            if side == self.kept {
                if side == 1 {
                    self.b.1 = self.b.1 * T::of(0.5);
                } else {
                    self.a.1 = self.a.1 * T::of(0.5);
                }
            }
            self.kept = side;
            if side == 1 {
                self.a = (t, d);
            } else {
                self.b = (t, d);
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

/// The spacing of the march's lattice (`Lattice`), as a fraction of the hit tolerance.
///
/// 1 is the largest safe spacing: a step to the next lattice point is then at most the
/// tolerance, and is taken from a point at least that far from every surface, so it
/// never passes the surface itself. At 2 the stability tests see thin and grazing
/// surfaces tunnelled.
pub const LATTICE: f64 = 1.0;

/// The points on a ray where the march looks for hits: spaced [`LATTICE`] times the hit
/// tolerance `cone * t + flat`, so at `(1 + LATTICE * cone)^i - flat / cone` for integer
/// `i` (at `i * LATTICE * flat` when `cone` is 0), whatever the march did before.
///
/// The march visits every lattice point that the cones of its earlier points do not
/// clear, so every march of a ray, culled or not, finds the same first lattice point
/// where the pixel cone touches a surface, whatever its steps were before.
#[derive(Clone, Copy)]
struct Lattice<T> {
    cone: T,
    flat: T,
    /// `log2(1 + LATTICE * cone)` if `cone > 0`, else the spacing.
    step: T,
}

impl<T: Real> Lattice<T> {
    fn new(cone: T, flat: T) -> Self {
        let step = if cone > T::ZERO { (T::ONE + T::of(LATTICE) * cone).log2() } else { T::of(LATTICE) * flat };
        Lattice { cone, flat, step }
    }

    /// The hit tolerance at distance `t`.
    fn tolerance(&self, t: T) -> T {
        self.cone * t + self.flat
    }

    /// Lattice point `i`.
    fn at(&self, i: i64) -> T {
        if self.cone > T::ZERO {
            (T::of(i as f64) * self.step).exp2() - self.flat / self.cone
        } else {
            T::of(i as f64) * self.step
        }
    }

    /// The plain step from `t`, where `d` less the tolerance is `g`: to the end of the
    /// point's cone, `t + g / (1 + cone)`, and at least to the next lattice point.
    fn plain_step(&self, t: T, g: T) -> T {
        let clear = t + g / (T::ONE + self.cone);
        // The next lattice point is at most one spacing, `LATTICE` tolerances, after `t`:
        // look it up only where the cone may end before it.
        if clear - t > T::of(2.0 * LATTICE) * self.tolerance(t) { clear } else { clear.max(self.next(t)) }
    }

    /// The first lattice point after `t`.
    fn next(&self, t: T) -> T {
        let x = if self.cone > T::ZERO {
            (t + self.flat / self.cone).max(T::of(1e-30)).log2() / self.step
        } else {
            t / self.step
        };
        // Rounding leaves `x` within one of the index of the last point at or before `t`
        // (points within 1e-30 of the eye share the first one).
        let i = x.f64().floor() as i64;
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

/// The step of the march's lattice for these tolerances, as the GPU kernel reads it
/// (`frame.march.z`).
pub(crate) fn lattice_step(cone: f32, flat: f32) -> f32 {
    Lattice::new(cone, flat).step
}

/// What a refinement step decided.
enum Settled<T> {
    /// A hit, at this depth.
    Hit(T),
    /// Not yet: evaluate at `next`.
    Next,
}

/// One pixel's result.
#[derive(Clone, Copy, Debug)]
pub struct PixelResult<T> {
    /// Linear RGB, before the sRGB transfer.
    pub color: V3<T>,
    /// Distance along the unit ray to the surface; infinite on a miss.
    pub depth: T,
    /// Unit surface normal; zero on a miss.
    pub normal: V3<T>,
    /// Dominant material; `u32::MAX` on a miss.
    pub material: u32,
    /// Sphere-tracing steps taken by the primary ray.
    pub steps: u32,
    /// Tape instructions evaluated by the primary ray.
    pub node_evals: u64,
}

/// Everything per frame that the per-pixel code reads.
struct Context<'a, T> {
    tape: &'a Tape,
    camera: &'a Camera,
    lighting: &'a Lighting,
    /// Per light, computed once per frame: unit direction, radiance, whether it casts shadows.
    lights: Vec<(V3<T>, V3<T>, bool)>,
    width: u32,
    height: u32,
    max_steps: u32,
    shadow_steps: u32,
    max_distance: T,
    /// The hit tolerance, and the march's lattice that it spaces.
    lattice: Lattice<T>,
    bounds: Option<(V3<T>, T)>,
    /// The smallest normal tap ([`TAP_FLOOR`]).
    tap_floor: T,
    cull: bool,
    /// With culling, the objects each tile's primary rays can reach.
    tiles: Option<TileLists>,
    /// Whether hits are shaded (else depth only).
    shading: bool,
    /// Instructions an unculled evaluation runs: the tape less its prunes.
    nodes: u64,
    omega: T,
}

/// The `[t0, t1]` interval where the ray is inside the sphere `(c, r)`, or `None`.
pub fn ray_sphere<T: Real>(o: V3<T>, d: V3<T>, c: V3<T>, r: T) -> Option<(T, T)> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.dot(oc) - r * r);
    if disc < T::ZERO {
        return None;
    }
    let s = disc.sqrt();
    Some((-b - s, -b + s))
}

impl<T: Real> Context<'_, T> {
    /// The scene's value at `p`, culled or not, and the instructions that took. `hint`
    /// is the object that won the last evaluation along this ray.
    fn value<V: StackValue<T>>(&self, p: V3<T>, stack: &mut Vec<V>, hint: &mut usize) -> (V, u64) {
        if self.cull {
            let (v, evals, winner) = eval_culled(self.tape, p, stack, *hint);
            *hint = winner;
            (v, evals)
        } else {
            (eval(self.tape, p, stack), self.nodes)
        }
    }

    /// A primary ray's distance: over its tile's `list` when there is one (`hint` is then
    /// a position in the list), else [`Self::value`].
    fn primary(&self, p: V3<T>, stack: &mut Vec<T>, hint: &mut usize, list: Option<&[u32]>) -> (T, u64) {
        let Some(list) = list else { return self.value(p, stack, hint) };
        let (v, evals, winner) = eval_listed(self.tape, list, p, stack, *hint);
        *hint = winner;
        (v, evals)
    }

    fn dist(&self, p: V3<T>, stack: &mut Vec<T>, hint: &mut usize) -> T {
        self.value(p, stack, hint).0
    }

    fn clip(&self, o: V3<T>, d: V3<T>) -> Option<(T, T)> {
        if self.tape.bounds.is_empty() {
            return None;
        }
        let (t0, t1) = match self.bounds {
            Some((c, r)) => ray_sphere(o, d, c, self.reach(o, c, r))?,
            None => (T::ZERO, self.max_distance),
        };
        let (t0, t1) = (t0.max(T::ZERO), t1.min(self.max_distance));
        if t0 <= t1 { Some((t0, t1)) } else { None }
    }

    /// The radius of a bounding sphere `(c, r)` grown by the hit tolerance at its far
    /// side from `o`: a ray hits where its pixel cone touches a surface, which may lie
    /// that much outside the sphere.
    fn reach(&self, o: V3<T>, c: V3<T>, r: T) -> T {
        r + self.lattice.cone * ((c - o).length() + r) + self.lattice.flat
    }

    /// [`Self::clip`], narrowed to the span over which the ray is inside the bounds of
    /// some object of `list`; `None` where it meets none of them.
    fn clip_listed(&self, o: V3<T>, d: V3<T>, list: &[u32]) -> Option<(T, T)> {
        let (t0, t1) = self.clip(o, d)?;
        let mut span: Option<(T, T)> = None;
        for &k in list {
            let b = &self.tape.objects[k as usize].bounds;
            if b.is_infinite() {
                return Some((t0, t1));
            }
            let c = v3(T::of(b.center.x), T::of(b.center.y), T::of(b.center.z));
            if let Some((a, z)) = ray_sphere(o, d, c, self.reach(o, c, T::of(b.radius))) {
                span = Some(span.map_or((a, z), |(sa, sz)| (sa.min(a), sz.max(z))));
            }
        }
        // The march starts a little before the first sphere: a shape whose sphere is its
        // own surface would otherwise start on it, rounded to either side.
        let (a, z) = span?;
        let (t0, t1) = (t0.max(a - T::of(1e-4) * a.abs()), t1.min(z));
        if t0 <= t1 { Some((t0, t1)) } else { None }
    }

    fn pixel(&self, i: u32, j: u32, stack: &mut Vec<T>, samples: &mut Vec<Sample<T>>) -> PixelResult<T> {
        let (o64, d64) = self.camera.ray(i, j, self.width, self.height);
        let o = v3(T::of(o64.x), T::of(o64.y), T::of(o64.z));
        let dir = v3(T::of(d64.x), T::of(d64.y), T::of(d64.z));
        let mut out = PixelResult {
            color: lighting_vec(self.lighting.background),
            depth: T::INFINITY,
            normal: V3::splat(T::ZERO),
            material: u32::MAX,
            steps: 0,
            node_evals: 0,
        };
        let list = self.tiles.as_ref().map(|t| t.list(i, j));
        let span = match list {
            Some(list) => self.clip_listed(o, dir, list),
            None => self.clip(o, dir),
        };
        let Some((t0, t1)) = span else { return out };
        let mut hint = 0;
        let hit = self.march(o, dir, t0, t1, list, stack, &mut hint, &mut out);
        // From here on every object counts: normals, materials and shadows leave the tile.
        if let Some(list) = list {
            hint = list[hint] as usize;
        }
        let Some(t) = hit else { return out };
        out.depth = t;
        if !self.shading {
            return out;
        }
        let p = o + dir * t;
        let tol = self.lattice.tolerance(t);
        let h = tol.max(T::of(1e-6) * p.length()).max(self.tap_floor);
        // The gradient is taken a tap's length back along the ray: a refined hit lies on
        // the surface, where the taps of a zero-thickness shape (a disc) would straddle it.
        let n = self.normal(p - dir * h, h, stack, &mut hint);
        let n = if n.dot(n) > T::ZERO { n } else { -dir };
        let s = self.value(p, samples, &mut hint).0;
        out.normal = n;
        out.material = s.material;
        out.color = self.shade(p, n, dir, &s, h, stack, &mut hint);
        out
    }

    /// Sphere-traces from `t0` to `t1` and returns the depth of the hit, if any, over
    /// the objects of `list` where there is one (a tile's).
    ///
    /// The march looks for the first point of the ray's [`Lattice`] where the pixel cone
    /// touches a surface: where `g`, `d` less the tolerance, is negative. `g` changes by
    /// at most `lip = 1 + cone` per unit along the ray, so a point clears the ray up to
    /// `t + g / lip`, its cone's end. The plain step (`Lattice::plain_step`) goes there,
    /// and at least to the next lattice point, so it passes no lattice point unseen.
    ///
    /// Steps are over-relaxed (Keinert et al. 2014): `w` times the plain one, with `w`
    /// at most `omega` and chosen per step by [`relaxation`]. When the cones of two
    /// consecutive points stop overlapping, the long step may have passed a contact: go
    /// back and take the plain step instead.
    ///
    /// `Refine` settles the contact: the surface near it, within `1e-6 t`, or the contact
    /// itself if the ray passes the surface within the cone. Every march of the ray stops
    /// at the same contact, however its steps went before.
    #[allow(clippy::too_many_arguments)]
    fn march(
        &self,
        o: V3<T>,
        dir: V3<T>,
        t0: T,
        t1: T,
        list: Option<&[u32]>,
        stack: &mut Vec<T>,
        hint: &mut usize,
        out: &mut PixelResult<T>,
    ) -> Option<T> {
        let mut omega = self.omega;
        let lattice = &self.lattice;
        let lip = T::ONE + lattice.cone;
        let mut t = t0;
        let (mut t_prev, mut d_prev) = (t0, T::ZERO);
        let mut refine: Option<Refine<T>> = None;
        // Whether the step to this point went past the plain one; whether the step from it
        // must be plain.
        let (mut relaxed, mut plain) = (false, false);
        while out.steps < self.max_steps {
            let (d, evals) = self.primary(o + dir * t, stack, hint, list);
            out.steps += 1;
            out.node_evals += evals;
            let tiny = T::of(1e-6) * t;
            let tol = lattice.tolerance(t);
            if let Some(r) = refine.as_mut() {
                match r.step(t, d, tiny) {
                    Settled::Hit(depth) => return Some(depth),
                    Settled::Next => t = r.next(t1),
                }
                continue;
            }
            if d == T::ZERO && out.steps == 1 {
                // The ray starts on a surface, where d and the tolerance are both 0: step
                // off it, without over-relaxation (whose fallback would step back), and
                // see which side the ray is on.
                omega = T::ONE;
                t = t + T::of(1e-6) * (T::ONE + t);
                continue;
            }
            let g = d - tol;
            let g_prev = d_prev - lattice.tolerance(t_prev);
            if relaxed && (g < T::ZERO || g + g_prev < lip * (t - t_prev)) {
                t = lattice.plain_step(t_prev, g_prev);
                (relaxed, plain) = (false, true);
                continue;
            }
            if g < T::ZERO {
                // Starting inside a solid, or already on the surface: the hit is here.
                if d <= T::ZERO && (d_prev <= T::ZERO || t <= t_prev) {
                    return Some(t);
                }
                if d >= T::ZERO && d <= tiny {
                    return Some(t);
                }
                let r = Refine::new((t_prev, d_prev), (t, d));
                t = r.next(t1);
                refine = Some(r);
                continue;
            }
            // None is left where the cone clears `t1`, or no lattice point is.
            let plain_step = lattice.plain_step(t, g);
            if plain_step >= t1 {
                return None;
            }
            // The first step, and the one after a fallback, are plain.
            let w = if plain || t <= t_prev { T::ONE } else { relaxation(omega, (d_prev - d) / (t - t_prev)) };
            let target = if w > T::ONE { plain_step.max((t + w * g / lip).min(t1)) } else { plain_step };
            (relaxed, plain) = (target > plain_step, false);
            (t_prev, d_prev) = (t, d);
            t = target;
        }
        // Out of steps while settling: still a hit.
        refine.map(|r| r.depth())
    }

    /// The tetrahedral four-tap gradient, normalised.
    fn normal(&self, p: V3<T>, h: T, stack: &mut Vec<T>, hint: &mut usize) -> V3<T> {
        let (one, m) = (T::ONE, -T::ONE);
        let taps = [v3(one, m, m), v3(m, m, one), v3(m, one, m), v3(one, one, one)];
        let mut g = V3::splat(T::ZERO);
        for k in taps {
            g = g + k * self.dist(p + k * h, stack, hint);
        }
        g.normalize_or_zero()
    }

    #[allow(clippy::too_many_arguments)]
    fn shade(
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
            let shadow =
                if shadows && self.shadow_steps > 0 { self.soft_shadow(origin, ld, h, stack, hint) } else { T::ONE };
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
        for _ in 0..self.shadow_steps {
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

fn lighting_vec<T: Real>(v: glam::Vec3) -> V3<T> {
    v3(T::of(v.x as f64), T::of(v.y as f64), T::of(v.z as f64))
}

/// The sRGB transfer function, as `rgba8unorm` storage rounds it.
pub fn encode_srgb(linear: f64) -> u8 {
    let c = linear.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5).floor() as u8
}

/// Renders a frame on the CPU in precision `T`: colour, depth, normals and material ids,
/// with exact step and node-evaluation counts.
pub fn render<T: Real>(tape: &Tape, camera: &Camera, lighting: &Lighting, settings: &RenderSettings) -> Result<Frame> {
    camera.validate()?;
    lighting.validate()?;
    settings.validate()?;
    let start = Instant::now();
    // Camera-relative coordinates: points near the eye stay small numbers in `T`.
    let origin = Tape::origin_for(camera.eye.as_dvec3());
    let (tape, camera) = (&tape.rebased(origin), &camera.relative_to(origin));
    let (cone, flat) = camera.pixel_footprint(settings.height);
    let eps = settings.epsilon as f64;
    let b = tape.bounds;
    let ctx = Context::<T> {
        tape,
        camera,
        lighting,
        lights: lighting
            .lights
            .iter()
            .map(|l| (lighting_vec(l.direction).normalize_or_zero(), lighting_vec(l.color), l.shadows))
            .collect(),
        width: settings.width,
        height: settings.height,
        max_steps: settings.max_steps,
        shadow_steps: settings.shadow_steps,
        max_distance: T::of(settings.max_distance as f64),
        lattice: Lattice::new(T::of(cone * eps), T::of(flat * eps)),
        bounds: (!b.is_infinite())
            .then(|| (v3(T::of(b.center.x), T::of(b.center.y), T::of(b.center.z)), T::of(b.radius))),
        tap_floor: T::of(TAP_FLOOR * tape.length_scale(settings.max_distance)),
        cull: settings.cull,
        tiles: settings
            .cull
            .then(|| TileLists::build(tape, camera, settings.width, settings.height, (cone * eps, flat * eps))),
        shading: settings.shading,
        nodes: tape.node_len() as u64,
        omega: T::of(settings.omega as f64),
    };
    let rows: Vec<Vec<PixelResult<T>>> = (0..settings.height)
        .into_par_iter()
        .map(|j| {
            let mut stack = Vec::with_capacity(tape.max_depth as usize);
            let mut samples = Vec::with_capacity(tape.max_depth as usize);
            (0..settings.width).map(|i| ctx.pixel(i, j, &mut stack, &mut samples)).collect()
        })
        .collect();
    let pixels: Vec<PixelResult<T>> = rows.into_iter().flatten().collect();
    let wall_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut frame = Frame::from_pixels(
        settings.width,
        settings.height,
        &pixels,
        wall_ms,
        format!("cpu-{}", std::any::type_name::<T>()),
    );
    if let Some(t) = &ctx.tiles {
        frame.stats.tiles = Some(t.tiles() as u64);
        frame.stats.objects_per_tile = Some(t.objects_per_tile());
        frame.stats.visible_objects = Some(t.visible_objects() as u64);
    }
    Ok(frame)
}

impl Frame {
    fn from_pixels<T: Real>(width: u32, height: u32, pixels: &[PixelResult<T>], wall_ms: f64, device: String) -> Frame {
        let mut color = image::RgbaImage::new(width, height);
        for (px, r) in color.pixels_mut().zip(pixels) {
            let c = r.color;
            *px = image::Rgba([encode_srgb(c.x.f64()), encode_srgb(c.y.f64()), encode_srgb(c.z.f64()), 255]);
        }
        let n = pixels.len() as f64;
        let steps: u64 = pixels.iter().map(|p| p.steps as u64).sum();
        let evals: u64 = pixels.iter().map(|p| p.node_evals).sum();
        Frame {
            width,
            height,
            color,
            depth: pixels.iter().map(|p| p.depth.f64() as f32).collect(),
            normals: Some(
                pixels
                    .iter()
                    .map(|p| [p.normal.x.f64() as f32, p.normal.y.f64() as f32, p.normal.z.f64() as f32])
                    .collect(),
            ),
            material_ids: Some(pixels.iter().map(|p| p.material).collect()),
            counts: pixels.iter().map(|p| [p.steps, p.node_evals.min(u32::MAX as u64) as u32]).collect(),
            stats: RenderStats {
                device,
                adapter: None,
                width,
                height,
                hits: pixels.iter().filter(|p| p.depth.is_finite()).count() as u64,
                steps_per_pixel: steps as f64 / n,
                node_evals_per_pixel: Some(evals as f64 / n),
                kernel: None,
                tiles: None,
                objects_per_tile: None,
                visible_objects: None,
                wall_ms,
                gpu_ms: None,
            },
        }
    }
}
