//! Clipping a ray to the bounds it can meet: the scene's sphere, and the spheres of a
//! tile's objects, each grown by the hit tolerance (`shaders/clip.wgsl` is the WGSL
//! twin); and a primary ray's steps through a repeat's copies, clipped to each own
//! copy's sphere (`copy_clip` in `shaders/folds.wgsl`).

use super::objects::RayState;
use super::pixel::Tracer;
use crate::compile::{Fold, FoldAxis, Tape};
use crate::real::{Real, V3, v3};
use crate::scene::{Stage, Stages};

/// The `[t0, t1]` interval where the unit ray is inside the sphere `(c, r)`, or `None`.
///
/// The half chord comes from the ray's closest approach to the centre, `h = |oc - b d|`,
/// as `(r - h)(r + h)`: the textbook `b^2 - (|oc|^2 - r^2)` subtracts two squares of the
/// eye's distance and cancels in `f32` once that distance is large against `r`.
fn ray_sphere<T: Real>(o: V3<T>, d: V3<T>, c: V3<T>, r: T) -> Option<(T, T)> {
    let oc = o - c;
    let b = oc.dot(d);
    let h = (oc - d * b).length();
    let disc = (r - h) * (r + h);
    if disc < T::ZERO {
        return None;
    }
    let s = disc.sqrt();
    Some((-b - s, -b + s))
}

impl<T: Real> Tracer<'_, T> {
    /// The interval `[t0, t1]` of the ray inside the scene's bounds, grown by the hit
    /// tolerance, and within `max_distance`; `None` where it is empty.
    pub fn clip(&self, o: V3<T>, d: V3<T>) -> Option<(T, T)> {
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
    pub fn clip_listed(&self, o: V3<T>, d: V3<T>, list: &[u32]) -> Option<(T, T)> {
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
}

/// The reach of a primary `ray`'s step from `p` through the copies of object `k`, where
/// its copies share their cells and the stages `clip` and `regions` are on (the kernel
/// finds it with the cells, in `fold_code`): to where it leaves the own copy's cell or
/// meets its bounding sphere ([`copy_clip`]); `-inf` for any other. An object of
/// stretched bounds (a bound primitive's) is not clipped: its bounding sphere's distance
/// over the stretch bounds its value, not the distance itself.
#[inline(always)]
pub(super) fn copies_reach<T: Real>(
    tape: &Tape,
    k: usize,
    p: V3<T>,
    ray: Option<&RayState<'_, T>>,
    floor: T,
    stages: Stages,
) -> T {
    let o = &tape.objects[k];
    match (ray, o.fold) {
        (Some(r), Some(f)) if stages.has(Stage::Clip) && stages.has(Stage::Regions) && o.bounds.stretch == 1.0 => {
            copy_clip(tape, &tape.folds[f as usize], p, r.dir, r.cone, floor)
        }
        _ => -T::INFINITY,
    }
}

/// The reach, as a distance (`ball_reach` in `cpu::objects`), of a primary ray's step
/// from `p` along the unit `dir`, of pixel cone `cone` and hit tolerance `floor` at
/// `p`, through the copies of `fold`: from outside the box of every copy, where the
/// pixel cone is under 1, to where the ray enters it grown by the tolerance, and on
/// from there (or from `p` inside it, or anywhere past that cone) to where the ray
/// leaves the own copy's cell, or meets that copy's bounding sphere grown by the
/// tolerance there, whichever comes first; `f32::MAX` where the ray misses the grown
/// box, and `-inf` where the fold does not clip ([`Fold::clear`]) or the point
/// is in that sphere. In the own copy's cell (unbounded past the grid's ends) every other
/// copy's sphere lies [`Fold::clear`] away, so while the tolerance stays under that,
/// only the own copy can be hit there (`docs/architecture.md`, Copies share their
/// cells). `copy_clip` in `shaders/folds.wgsl` is the twin.
#[inline(always)]
pub(super) fn copy_clip<T: Real>(tape: &Tape, fold: &Fold, p: V3<T>, dir: V3<T>, cone: T, floor: T) -> T {
    let to_frame = &tape.domains[fold.stage as usize].to_frame;
    let scale = T::of(to_frame.scale);
    let clear = T::of(fold.clear) * scale;
    if clear <= floor {
        return -T::INFINITY;
    }
    let x = to_frame.apply(p);
    let m = to_frame.matrix;
    let row = |r: usize| v3(T::of(m.col(0)[r]), T::of(m.col(1)[r]), T::of(m.col(2)[r]));
    let u = if to_frame.translation_only { dir } else { v3(row(0).dot(dir), row(1).dot(dir), row(2).dot(dir)) };
    let big = T::of(f32::MAX as f64);
    // Outside the box of every copy, the ray is clear to where it enters that box grown
    // by the tolerance, which is at most its value `grow` where the ray leaves the
    // sphere about the box grown by `grow` (frame units); past it, the ray never comes
    // that near the box.
    let (lo, hi) = (fold.grid[0], fold.grid[1]);
    let (lo, hi) = (v3(T::of(lo.x), T::of(lo.y), T::of(lo.z)), v3(T::of(hi.x), T::of(hi.y), T::of(hi.z)));
    // A cone of 1 or more grows the tolerance as fast as the ray goes: no grown box
    // bounds where it comes near, and the ray steps through the cell it is in.
    let outside = cone < T::ONE && (x.x < lo.x || x.y < lo.y || x.z < lo.z || x.x > hi.x || x.y > hi.y || x.z > hi.z);
    let entry = match outside {
        false => T::ZERO,
        true => {
            let far = (x - (lo + hi) * T::of(0.5)).length() + (hi - lo).length() * T::of(0.5);
            let grow = V3::splat((floor / scale + cone * far) / (T::ONE - cone));
            let Some(s) = box_entry(x, u, lo - grow, hi + grow) else { return big };
            s
        }
    };
    let reach = |length: T| length * (T::ONE + cone) + floor;
    let (x, floor_in) = (x + u * entry, floor + cone * entry);
    if clear <= floor_in {
        return reach(entry);
    }
    // The ray within the cell, and where the tolerance stays under `clear`.
    let mut exit = if cone > T::ZERO { (clear - floor_in) / cone } else { big };
    let centre = fold.child.center;
    let mut w = [x.x - T::of(centre.x), x.y - T::of(centre.y), x.z - T::of(centre.z)];
    let (xs, us) = ([x.x, x.y, x.z], [u.x, u.y, u.z]);
    for a in 0..3 {
        if let FoldAxis::Repeat { spacing, half, .. } = fold.axes[a] {
            let own = fold.axes[a].own(xs[a]);
            let (spacing, half) = (T::of(spacing), T::of(half));
            w[a] = xs[a] - spacing * (own - half) - T::of(centre[a]);
            let wall = T::of(0.5) * spacing;
            if us[a] > T::ZERO && own < half + half {
                exit = exit.min((wall - w[a]) / us[a]);
            } else if us[a] < T::ZERO && own > T::ZERO {
                exit = exit.min((-wall - w[a]) / us[a]);
            }
        }
    }
    let exit = exit.max(T::ZERO);
    let w = v3(w[0], w[1], w[2]);
    let r = T::of(fold.child.radius) + (floor_in + cone * exit) / scale;
    let (a, b, c) = (u.dot(u), w.dot(u), w.dot(w) - r * r);
    if c <= T::ZERO {
        return if outside { reach(entry) } else { -T::INFINITY };
    }
    let disc = b * b - a * c;
    let exit = if b < T::ZERO && disc >= T::ZERO { exit.min((-b - disc.sqrt()) / a) } else { exit };
    reach(entry + exit)
}

/// How far along `u` (per world unit of the ray) from `x` the ray enters the box
/// `lo..=hi`, or 0 inside it; `None` where it misses it (`box_entry` in
/// `shaders/folds.wgsl`).
#[inline(always)]
fn box_entry<T: Real>(x: V3<T>, u: V3<T>, lo: V3<T>, hi: V3<T>) -> Option<T> {
    let (mut near, mut far) = (T::ZERO, T::of(f32::MAX as f64));
    for (x, u, lo, hi) in [(x.x, u.x, lo.x, hi.x), (x.y, u.y, lo.y, hi.y), (x.z, u.z, lo.z, hi.z)] {
        if u == T::ZERO {
            if x < lo || x > hi {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo - x) / u, (hi - x) / u);
        (near, far) = (near.max(a.min(b)), far.min(a.max(b)));
    }
    (near <= far).then_some(near)
}
