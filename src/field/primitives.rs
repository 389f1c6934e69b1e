//! The canonical distance functions of the primitives, generic over precision.
//! `shaders/primitives.wgsl` is a line-for-line translation, held to this file function by
//! function by `tests/suite/functions.rs`.

use crate::real::{Real, V2, V3, v2, v3};
use crate::scene::PrimitiveKind;

/// The distance from `p` to a primitive of kind `kind`, whose packed parameters (see
/// [`primitive_params`](crate::compile::primitive_params)) start at `q[0]`.
#[inline(always)]
pub fn primitive<T: Real>(kind: PrimitiveKind, p: V3<T>, q: &[f64]) -> T {
    let c = |i: usize| T::of(q[i]);
    match kind {
        PrimitiveKind::Sphere => p.length() - c(0),
        PrimitiveKind::Box => sd_box(p, v3(c(0), c(1), c(2))),
        PrimitiveKind::RoundBox => sd_box(p, v3(c(0), c(1), c(2)) - V3::splat(c(3))) - c(3),
        PrimitiveKind::BoxFrame => box_frame(p, v3(c(0), c(1), c(2)), c(3)),
        PrimitiveKind::Torus => v2(v2(p.x, p.z).length() - c(0), p.y).length() - c(1),
        PrimitiveKind::CappedTorus => {
            let (ra, rb, sc) = (c(0), c(1), v2(c(2), c(3)));
            let px = p.x.abs();
            let k = if sc.y * px > sc.x * p.y { px * sc.x + p.y * sc.y } else { v2(px, p.y).length() };
            (p.dot(p) + ra * ra - T::of(2.0) * ra * k).max(T::ZERO).sqrt() - rb
        }
        PrimitiveKind::Capsule => {
            // The segment from `a` along the unit `u` for `len`: no squared length, which
            // would overflow for a segment longer than 1.8e19.
            let (a, r, u, len) = (v3(c(0), c(1), c(2)), c(3), v3(c(4), c(5), c(6)), c(7));
            let pa = p - a;
            (pa - u * pa.dot(u).clamp(T::ZERO, len)).length() - r
        }
        PrimitiveKind::VerticalCapsule => {
            let h = c(0);
            v3(p.x, p.y - p.y.clamp(-h, h), p.z).length() - c(1)
        }
        PrimitiveKind::Cylinder => {
            let d = v2(v2(p.x, p.z).length(), p.y).abs() - v2(c(1), c(0));
            rect_outside(d)
        }
        PrimitiveKind::RoundedCylinder => {
            let (h, ra, rb) = (c(0), c(1), c(2));
            let d = v2(v2(p.x, p.z).length() - ra + rb, p.y.abs() - h + rb);
            rect_outside(d) - rb
        }
        PrimitiveKind::Ellipsoid => {
            // The bound `k0 (k0 - 1) / k1`, `k0 = |p / r|`, `k1 = |p / r^2|`, in terms that
            // stay in f32's range however thin the ellipsoid (`docs/stability.md`,
            // Shapes past f32's range): `iota = m / r` for the smallest radius `m`.
            let (iota, m) = (v3(c(0), c(1), c(2)), c(3));
            let a = p.abs().max_elem();
            if a == T::ZERO {
                return -m;
            }
            let u = p.div_v(V3::splat(a)).mul_v(iota);
            let su = u.abs().max_elem();
            let uh = u.div_v(V3::splat(su));
            let w = uh.mul_v(iota);
            let sw = w.abs().max_elem();
            let lu = uh.length();
            lu * (a * su * lu - m) / (sw * w.div_v(V3::splat(sw)).length())
        }
        PrimitiveKind::HexPrism => {
            let (h, len) = (c(0), c(1));
            let k = v3(T::of(-0.866_025_403_784_438_6), T::of(0.5), T::of(0.577_350_269_189_625_8));
            let p = p.abs();
            let kxy = v2(k.x, k.y);
            let m = T::of(2.0) * kxy.dot(v2(p.x, p.y)).min(T::ZERO);
            let (px, py) = (p.x - m * k.x, p.y - m * k.y);
            let d = v2(v2(px - px.clamp(-k.z * h, k.z * h), py - h).length() * (py - h).sign(), p.z - len);
            rect_outside(d)
        }
        PrimitiveKind::TriPrism => {
            let (r, len) = (c(0), c(1));
            let q = p.abs();
            (q.z - len).max((q.x * T::of(0.866_025_403_784_438_6) + p.y * T::of(0.5)).max(-p.y) - r * T::of(0.5))
        }
        PrimitiveKind::Cone => {
            let qv = v2(c(0), -c(1));
            let w = v2(v2(p.x, p.z).length(), p.y);
            let a = w - qv * (w.dot(qv) / qv.dot(qv)).clamp(T::ZERO, T::ONE);
            let b = w - v2(qv.x * (w.x / qv.x).clamp(T::ZERO, T::ONE), qv.y);
            let k = qv.y.sign();
            let d = a.dot(a).min(b.dot(b));
            let s = (k * (w.x * qv.y - w.y * qv.x)).max(k * (w.y - qv.y));
            d.sqrt() * s.sign()
        }
        PrimitiveKind::CappedCone => {
            let (h, r1, r2) = (c(0), c(1), c(2));
            let q = v2(v2(p.x, p.z).length(), p.y);
            let k1 = v2(r2, h);
            let k2 = v2(r2 - r1, T::of(2.0) * h);
            let ca = v2(q.x - q.x.min(if q.y < T::ZERO { r1 } else { r2 }), q.y.abs() - h);
            let cb = q - k1 + k2 * ((k1 - q).dot(k2) / k2.dot(k2)).clamp(T::ZERO, T::ONE);
            let s = if cb.x < T::ZERO && ca.y < T::ZERO { -T::ONE } else { T::ONE };
            s * ca.dot(ca).min(cb.dot(cb)).sqrt()
        }
        PrimitiveKind::Plane => p.dot(v3(c(0), c(1), c(2))) + c(3),
    }
}

fn sd_box<T: Real>(p: V3<T>, b: V3<T>) -> T {
    let q = p.abs() - b;
    q.max_s(T::ZERO).length() + q.max_elem().min(T::ZERO)
}

/// `length(max(d, 0)) + min(max(d.x, d.y), 0)`: the distance to a rectangle from its
/// per-axis excesses.
fn rect_outside<T: Real>(d: V2<T>) -> T {
    d.x.max(d.y).min(T::ZERO) + d.max_s(T::ZERO).length()
}

fn box_frame<T: Real>(p: V3<T>, b: V3<T>, e: T) -> T {
    let p = p.abs() - b;
    let q = (p + V3::splat(e)).abs() - V3::splat(e);
    let arm = |a: V3<T>| a.max_s(T::ZERO).length() + a.max_elem().min(T::ZERO);
    arm(v3(p.x, q.y, q.z)).min(arm(v3(q.x, p.y, q.z))).min(arm(v3(q.x, q.y, p.z)))
}
