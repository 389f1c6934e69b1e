//! Clipping a ray to the bounds it can meet: the scene's sphere, and the spheres of a
//! tile's objects, each grown by the hit tolerance. `shaders/clip.wgsl` is the WGSL twin.

use super::pixel::Tracer;
use crate::real::{Real, V3, v3};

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
