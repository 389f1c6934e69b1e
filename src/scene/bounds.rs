//! Conservative bounding spheres.

use glam::DVec3;

use super::Transform;

/// A sphere that contains a shape. An infinite radius means "unbounded".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Centre.
    pub center: DVec3,
    /// Radius; `f64::INFINITY` for unbounded shapes, negative for the empty set.
    pub radius: f64,
}

impl Bounds {
    /// Contains nothing.
    pub const EMPTY: Bounds = Bounds { center: DVec3::ZERO, radius: -1.0 };

    /// Whether the shape is unbounded.
    pub fn is_infinite(&self) -> bool {
        self.radius == f64::INFINITY
    }

    /// Whether the sphere contains nothing.
    pub fn is_empty(&self) -> bool {
        self.radius < 0.0
    }

    /// The smallest sphere containing both.
    pub fn union(&self, o: &Bounds) -> Bounds {
        if self.is_empty() {
            return *o;
        }
        if o.is_empty() {
            return *self;
        }
        if self.is_infinite() || o.is_infinite() {
            return Bounds { center: DVec3::ZERO, radius: f64::INFINITY };
        }
        let d = (o.center - self.center).length();
        if d + o.radius <= self.radius {
            return *self;
        }
        if d + self.radius <= o.radius {
            return *o;
        }
        let radius = (d + self.radius + o.radius) * 0.5;
        let center = self.center + (o.center - self.center) * ((radius - self.radius) / d);
        Bounds { center, radius }
    }

    /// A sphere containing the intersection: the smaller of the two.
    pub fn intersection(&self, o: &Bounds) -> Bounds {
        if self.radius <= o.radius { *self } else { *o }
    }

    /// The sphere with its radius grown by `by`.
    pub fn grown(&self, by: f64) -> Bounds {
        if self.is_empty() { *self } else { Bounds { radius: self.radius + by, ..*self } }
    }

    /// The sphere placed by `t`.
    pub fn transformed(&self, t: &Transform) -> Bounds {
        if self.is_empty() || self.is_infinite() {
            return *self;
        }
        Bounds { center: t.to_daffine().transform_point3(self.center), radius: self.radius * t.scale as f64 }
    }

    /// The parameter interval `[t0, t1]` where the ray `o + t d` (unit `d`) is inside the
    /// sphere, or `None` if it misses.
    pub fn ray_interval(&self, o: DVec3, d: DVec3) -> Option<(f64, f64)> {
        if self.is_empty() {
            return None;
        }
        if self.is_infinite() {
            return Some((f64::NEG_INFINITY, f64::INFINITY));
        }
        let oc = o - self.center;
        let b = oc.dot(d);
        let c = oc.length_squared() - self.radius * self.radius;
        let disc = b * b - c;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        Some((-b - s, -b + s))
    }
}
