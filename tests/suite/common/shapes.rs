//! Analytic shapes: the closed-form oracle of the tracer and stability tests.

use glam::{DQuat, DVec3};

/// An analytic convex shape.
#[derive(Clone, Copy, Debug)]
pub enum Shape {
    Sphere {
        c: DVec3,
        r: f64,
    },
    /// A box of half extents `h`, rotated by `q` and then moved to `c`.
    Box {
        c: DVec3,
        q: DQuat,
        h: DVec3,
    },
    /// The half-space `dot(n, p) + offset <= 0`, `n` unit.
    Plane {
        n: DVec3,
        offset: f64,
    },
    /// A horizontal disc of radius `r` (a cylinder of zero height).
    Disc {
        c: DVec3,
        r: f64,
    },
    /// The points within `r` of the segment from `a` along the unit `u` for `len`.
    Capsule {
        a: DVec3,
        u: DVec3,
        len: f64,
        r: f64,
    },
    /// The points within `r` of the box of half extents `h`, rotated by `q` and then
    /// moved to `c`: its union of three boxes, each grown by `r` along one axis, and a
    /// capsule along each of its twelve edges.
    RoundedBox {
        c: DVec3,
        q: DQuat,
        h: DVec3,
        r: f64,
    },
}

impl Shape {
    /// The signed distance at `p`.
    pub fn sd(&self, p: DVec3) -> f64 {
        match *self {
            Shape::Sphere { c, r } => (p - c).length() - r,
            Shape::Box { c, q, h } => {
                let l = (q.conjugate() * (p - c)).abs();
                if l.cmple(h).all() { -(h - l).min_element() } else { (l - l.min(h)).length() }
            }
            Shape::Plane { n, offset } => n.dot(p) + offset,
            Shape::Disc { c, r } => {
                let q = p - c;
                let radial = (q.x.hypot(q.z) - r).max(0.0);
                radial.hypot(q.y)
            }
            Shape::Capsule { a, u, len, r } => {
                let q = p - a;
                (q - u * q.dot(u).clamp(0.0, len)).length() - r
            }
            Shape::RoundedBox { c, q, h, r } => Shape::Box { c, q, h }.sd(p) - r,
        }
    }

    /// A rounded box's convex parts (see [`Shape::RoundedBox`]), whose union it is.
    fn rounded_box_parts(c: DVec3, q: DQuat, h: DVec3, r: f64) -> Vec<Shape> {
        let mut parts: Vec<Shape> = (0..3)
            .map(|i| {
                let mut grown = h;
                grown[i] += r;
                Shape::Box { c, q, h: grown }
            })
            .collect();
        for axis in 0..3 {
            let u = q * DVec3::AXES[axis];
            let (j, k) = ((axis + 1) % 3, (axis + 2) % 3);
            for (sj, sk) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
                let mut start = DVec3::ZERO;
                (start[axis], start[j], start[k]) = (-h[axis], sj * h[j], sk * h[k]);
                parts.push(Shape::Capsule { a: c + q * start, u, len: 2.0 * h[axis], r });
            }
        }
        parts
    }

    /// The first intersection `t >= 0` of the ray `o + t d` (unit `d`, `o` outside), and the
    /// outward normal there.
    pub fn hit(&self, o: DVec3, d: DVec3) -> Option<(f64, DVec3)> {
        match *self {
            Shape::Sphere { c, r } => {
                let oc = o - c;
                let b = oc.dot(d);
                let disc = b * b - (oc.length_squared() - r * r);
                if disc < 0.0 {
                    return None;
                }
                let t = -b - disc.sqrt();
                (t >= 0.0 && r > 0.0).then(|| (t, (o + d * t - c) / r))
            }
            Shape::Box { c, q, h } => {
                // Slabs in the box's frame.
                let (lo, ld) = (q.conjugate() * (o - c), q.conjugate() * d);
                let (mut t_near, mut t_far, mut axis) = (f64::NEG_INFINITY, f64::INFINITY, 0);
                for i in 0..3 {
                    if ld[i] == 0.0 {
                        if lo[i].abs() > h[i] {
                            return None;
                        }
                        continue;
                    }
                    let (t0, t1) = ((-h[i] - lo[i]) / ld[i], (h[i] - lo[i]) / ld[i]);
                    let (t0, t1) = (t0.min(t1), t0.max(t1));
                    if t0 > t_near {
                        t_near = t0;
                        axis = i;
                    }
                    t_far = t_far.min(t1);
                }
                if t_near > t_far || t_near < 0.0 {
                    return None;
                }
                let mut n = DVec3::ZERO;
                n[axis] = -ld[axis].signum();
                Some((t_near, q * n))
            }
            Shape::Plane { n, offset } => {
                let nd = n.dot(d);
                if nd >= 0.0 {
                    return None;
                }
                let t = -(n.dot(o) + offset) / nd;
                (t >= 0.0).then_some((t, n))
            }
            Shape::Disc { c, r } => {
                let t = (c.y - o.y) / d.y;
                let q = o + d * t - c;
                (d.y != 0.0 && t >= 0.0 && q.x.hypot(q.z) <= r).then(|| (t, DVec3::new(0.0, -d.y.signum(), 0.0)))
            }
            Shape::Capsule { a, u, len, r } => {
                // The infinite cylinder about the axis, where its hit projects inside the
                // segment, and the spheres at both ends: the nearest of them.
                let ends = [a, a + u * len].map(|c| Shape::Sphere { c, r }.hit(o, d));
                let (oa, dp) = (o - a - u * (o - a).dot(u), d - u * d.dot(u));
                let (qa, qb, qc) = (dp.length_squared(), oa.dot(dp), oa.length_squared() - r * r);
                let disc = qb * qb - qa * qc;
                let body = (qa > 0.0 && disc >= 0.0)
                    .then(|| (-qb - disc.sqrt()) / qa)
                    .filter(|&t| t >= 0.0 && (0.0..=len).contains(&(o + d * t - a).dot(u)))
                    .map(|t| (t, (oa + dp * t) / r));
                ends.into_iter().chain([body]).flatten().min_by(|x, y| x.0.total_cmp(&y.0))
            }
            // The first hit of a union of convex parts is the nearest of theirs.
            Shape::RoundedBox { c, q, h, r } => Shape::rounded_box_parts(c, q, h, r)
                .iter()
                .filter_map(|part| part.hit(o, d))
                .min_by(|x, y| x.0.total_cmp(&y.0)),
        }
    }

    /// The gradient of `sd` at `p`: the analytic normal of the nearest surface feature.
    pub fn gradient(&self, p: DVec3) -> DVec3 {
        match *self {
            Shape::Sphere { c, .. } => (p - c).normalize(),
            Shape::Box { c, q, h } => {
                let l = q.conjugate() * (p - c);
                let a = l.abs();
                let g = if a.cmple(h).all() {
                    // Inside: the nearest face.
                    let gap = h - a;
                    let i = if gap.x <= gap.y && gap.x <= gap.z {
                        0
                    } else if gap.y <= gap.z {
                        1
                    } else {
                        2
                    };
                    let mut n = DVec3::ZERO;
                    n[i] = l[i].signum();
                    n
                } else {
                    (l - l.clamp(-h, h)).normalize()
                };
                q * g
            }
            Shape::Plane { n, .. } => n,
            Shape::Disc { c, r } => {
                let q = p - c;
                let radial = (q.x.hypot(q.z) - r).max(0.0);
                let out = DVec3::new(q.x, 0.0, q.z).normalize_or_zero() * radial;
                (out + DVec3::Y * q.y).normalize()
            }
            Shape::Capsule { a, u, len, .. } => {
                let q = p - a;
                (q - u * q.dot(u).clamp(0.0, len)).normalize()
            }
            Shape::RoundedBox { c, q, h, .. } => Shape::Box { c, q, h }.gradient(p),
        }
    }

    /// The smallest `sd(o + t d) - tol(t)` over `t` in `[0, t_end]`, by golden-section search:
    /// convex shapes make `sd` convex along a line, and `tol` is affine.
    pub fn min_clearance(&self, o: DVec3, d: DVec3, t_end: f64, tol: &dyn Fn(f64) -> f64) -> f64 {
        let f = |t: f64| self.sd(o + d * t) - tol(t);
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let (mut a, mut b) = (0.0, t_end);
        for _ in 0..200 {
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            if f(x1) < f(x2) { b = x2 } else { a = x1 }
        }
        f(0.5 * (a + b)).min(f(0.0)).min(f(t_end))
    }
}
