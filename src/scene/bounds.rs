//! Conservative bounding spheres, of shapes and of every node of a scene.

use rustc_hash::FxHashMap;

use glam::DVec3;

use super::{BlendOp, Modifier, NodeKind, Scene, SmoothKernel, Transform};

/// A sphere that contains a shape. An infinite radius means "unbounded".
///
/// Outside the sphere, the shape's distance field is at least the distance to the sphere
/// divided by `stretch` (1 for exact fields). That is what lets an evaluator skip a
/// shape whose sphere is farther than a distance it already has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Centre.
    pub center: DVec3,
    /// Radius; `f64::INFINITY` for unbounded shapes, negative for the empty set.
    pub radius: f64,
    /// How much the field may underestimate the distance to the sphere (at least 1).
    pub stretch: f64,
}

impl Bounds {
    /// Contains nothing.
    pub const EMPTY: Bounds = Bounds { center: DVec3::ZERO, radius: -1.0, stretch: 1.0 };
    /// Contains everything: its lower bound is `-inf` everywhere.
    pub const UNBOUNDED: Bounds = Bounds { center: DVec3::ZERO, radius: f64::INFINITY, stretch: 1.0 };

    /// A lower bound of the shape's distance at `p` from the sphere alone: the distance
    /// to the sphere over `stretch` outside it, and `-inf` inside or when unbounded.
    pub fn lower_bound(&self, p: DVec3) -> f64 {
        let d = (p - self.center).length() - self.radius;
        if self.is_infinite() || d <= 0.0 { f64::NEG_INFINITY } else { d / self.stretch }
    }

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
        let stretch = self.stretch.max(o.stretch);
        if self.is_infinite() || o.is_infinite() {
            return Bounds { center: DVec3::ZERO, radius: f64::INFINITY, stretch };
        }
        let d = (o.center - self.center).length();
        if d + o.radius <= self.radius {
            return Bounds { stretch, ..*self };
        }
        if d + self.radius <= o.radius {
            return Bounds { stretch, ..*o };
        }
        let radius = (d + self.radius + o.radius) * 0.5;
        let center = self.center + (o.center - self.center) * ((radius - self.radius) / d);
        Bounds { center, radius, stretch }
    }

    /// A sphere containing the intersection: the smaller of the two.
    pub fn intersection(&self, o: &Bounds) -> Bounds {
        let stretch = self.stretch.max(o.stretch);
        Bounds { stretch, ..if self.radius <= o.radius { *self } else { *o } }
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
        Bounds {
            center: t.to_daffine().transform_point3(self.center),
            radius: self.radius * t.scale as f64,
            stretch: self.stretch,
        }
    }
}

/// A node's field as a core sphere and a sag: the field is at least the core's lower
/// bound ([`Bounds::lower_bound`]) less `sag`, as smooth unions lower it.
#[derive(Clone, Copy)]
struct Sagging {
    core: Bounds,
    sag: f64,
}

/// How far below the minimum of its operands' cores a smooth union of thickness `k` may
/// go, where they go `sag_a` and `sag_b` below theirs.
///
/// One blend lowers its operands' minimum by at most `k` (where they are equal), so the
/// sag is at most the larger operand's plus `k`. Where one operand is exact (sag 0, as
/// every primitive of a chain is), the polynomial kernels do better: with `e` the other's
/// sag, `x` the exact operand's value less the other's, and `s` the kernel's support
/// (`4k`, `6k`), the new sag is at most `min(e, x) + k (1 - x/s)^n` (`n` = 2, 3) for
/// `0 < x < s`, and `k` for `x <= 0`; its largest is `e + k (1 - e/s)^n` (at `x = e`), which
/// stays at most `s`. So a chain of any length sags by at most the support, where adding
/// `k` a blend would sag by `k` times its length.
fn smooth_union_sag(kernel: SmoothKernel, k: f64, sag_a: f64, sag_b: f64) -> f64 {
    let (low, high) = (sag_a.min(sag_b), sag_a.max(sag_b));
    if k == 0.0 {
        return high;
    }
    let (support, power) = match kernel {
        SmoothKernel::Quadratic => (4.0 * k, 2),
        SmoothKernel::Cubic => (6.0 * k, 3),
        _ => return high + k,
    };
    match low == 0.0 {
        true if high >= support => high,
        true => k.max(high + k * (1.0 - high / support).powi(power)),
        false => high + k,
    }
}

/// A sphere about every copy that `modifier` makes of a child within `b`, in the
/// modifier's frame: the mirror images of its centre lie within its distance from the
/// mirrors, a repeat's copies within the grid's half-diagonal of it, a polar repeat's
/// within its distance from the axis, and an elongation's halves within its extent's
/// length of it (the child's field at the moved point lies within that of its field
/// at the point).
fn copies_bounds(modifier: &Modifier, b: Bounds) -> Bounds {
    if b.is_empty() || b.is_infinite() {
        return b;
    }
    let (center, spread) = match *modifier {
        Modifier::Round { .. }
        | Modifier::Onion { .. }
        | Modifier::Twist { .. }
        | Modifier::Bend { .. }
        | Modifier::Displace { .. } => return b,
        Modifier::Mirror { axes } => {
            let kept = DVec3::from_array(axes.map(|a| if a { 0.0 } else { 1.0 }));
            (b.center * kept, (b.center - b.center * kept).length())
        }
        // Copies without end have no bounds.
        Modifier::Repeat { counts, .. } if counts.contains(&0) => return Bounds::UNBOUNDED,
        Modifier::Repeat { spacing, counts } => {
            let half = DVec3::from_array(counts.map(|n| (n as f64 - 1.0) / 2.0));
            (b.center, (spacing.as_dvec3() * half).length())
        }
        Modifier::Polar { .. } => (DVec3::new(0.0, b.center.y, 0.0), b.center.x.hypot(b.center.z)),
        Modifier::Elongate { extent } => (b.center, extent.as_dvec3().length()),
    };
    Bounds { center, radius: b.radius + spread, stretch: b.stretch }
}

/// The bounding sphere of a warp over a child within `b` (its surface's, in the warp's
/// frame), of stretch 1: the warp's value is at least the distance to it
/// (`field::modifiers::warp`). A twist turns each point about the y axis, keeping its
/// distance `r` from the axis and its `y`, and a point of the child's sphere lies within
/// `|c_xz| + radius` of the axis's point at the centre's `y` (`(a + u)^2 + w^2` is at most
/// `(a + radius)^2` where `u^2 + w^2` is at most `radius^2`); a bend likewise about z. A
/// displacement's surface lies where the child's field is within its amplitude of 0,
/// within the child's sphere grown by the amplitude times the stretch. Other modifiers
/// keep `b`.
pub(crate) fn warp_bounds(modifier: &Modifier, b: Bounds) -> Bounds {
    if b.is_empty() || b.is_infinite() {
        return b;
    }
    let c = b.center;
    match *modifier {
        Modifier::Twist { .. } => {
            Bounds { center: DVec3::new(0.0, c.y, 0.0), radius: c.x.hypot(c.z) + b.radius, stretch: 1.0 }
        }
        Modifier::Bend { .. } => {
            Bounds { center: DVec3::new(0.0, 0.0, c.z), radius: c.x.hypot(c.y) + b.radius, stretch: 1.0 }
        }
        Modifier::Displace { amplitude, .. } => {
            Bounds { center: c, radius: b.radius + amplitude as f64 * b.stretch, stretch: 1.0 }
        }
        _ => b,
    }
}

impl Scene {
    /// The bounding sphere of every node in its parent's frame (after its own transform),
    /// indexed like [`Scene::nodes`]. Conservative: the node's surface lies inside, and its
    /// field is at least the distance to the sphere over [`Bounds::stretch`].
    ///
    /// A subtraction or xor of two operands of the same geometry (`A - A`, hard or smooth)
    /// is empty, [`Bounds::EMPTY`]: its field, `max(a, -a) = |a|` or a smooth maximum above
    /// it, is never negative. The compiler leaves empty nodes out.
    pub fn node_bounds(&self) -> Vec<Bounds> {
        let geometry = self.geometry_ids();
        let mut out: Vec<Bounds> = Vec::with_capacity(self.nodes.len());
        // Per node, in its parent's frame, its core and its sag (`Sagging`).
        let mut sagging: Vec<Sagging> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let local = match node.kind {
                NodeKind::Primitive { shape, .. } => {
                    let (center, radius) = shape.local_bounds();
                    Sagging { core: Bounds { center, radius, stretch: shape.bound_stretch() }, sag: 0.0 }
                }
                // The child's field less at most the modifier's reach (`|d| - t` is at least
                // `d - t`): its core, sagging that much more.
                // A modifier that moves points is the minimum over copies of the child:
                // each copy's core, within one sphere about them all.
                // A warp is at least the distance to its bounds.
                NodeKind::Modifier { modifier, child } if modifier.kind().is_warp() => {
                    Sagging { core: warp_bounds(&modifier, out[child.index()]), sag: 0.0 }
                }
                NodeKind::Modifier { modifier, child } => {
                    let c = sagging[child.index()];
                    Sagging { core: copies_bounds(&modifier, c.core), sag: c.sag + modifier.reach() as f64 }
                }
                NodeKind::Blend { blend, a, b } => {
                    let (sa, sb) = (sagging[a.index()], sagging[b.index()]);
                    let exact = |b: Bounds| Sagging { core: b, sag: 0.0 };
                    match blend.op {
                        BlendOp::Subtraction | BlendOp::SmoothSubtraction | BlendOp::Xor
                            if geometry[a.index()] == geometry[b.index()] =>
                        {
                            exact(Bounds::EMPTY)
                        }
                        // Both at least the minimum, less the larger sag.
                        BlendOp::Union | BlendOp::Xor => {
                            Sagging { core: sa.core.union(&sb.core), sag: sa.sag.max(sb.sag) }
                        }
                        BlendOp::SmoothUnion => Sagging {
                            core: sa.core.union(&sb.core),
                            sag: smooth_union_sag(blend.kernel, blend.k as f64, sa.sag, sb.sag),
                        },
                        // At least either operand (`max(a, b)` and the smooth maximum above
                        // it): within the smaller one's bounds.
                        BlendOp::Intersection | BlendOp::SmoothIntersection => {
                            let (ba, bb) = (out[a.index()], out[b.index()]);
                            let stretch = ba.stretch.max(bb.stretch);
                            exact(Bounds { stretch, ..if ba.radius <= bb.radius { ba } else { bb } })
                        }
                        // At least `a`.
                        BlendOp::Subtraction | BlendOp::SmoothSubtraction => {
                            let (ba, bb) = (out[a.index()], out[b.index()]);
                            exact(Bounds { stretch: ba.stretch.max(bb.stretch), ..ba })
                        }
                    }
                }
            };
            let placed =
                Sagging { core: local.core.transformed(&node.transform), sag: local.sag * node.transform.scale as f64 };
            // The field is at least the core's bound less the sag, so the surface lies
            // within the core grown by the sag, times the stretch.
            out.push(placed.core.grown(placed.core.stretch * placed.sag));
            sagging.push(placed);
        }
        out
    }

    /// An id per node that a subtraction or xor compares, indexed like [`Scene::nodes`]:
    /// equal for two nodes exactly when they have the same geometry (the same primitives
    /// with the same parameters, blends and transforms, whatever their materials), and
    /// `None` for the nodes under no subtraction or xor, which nothing compares. A scene
    /// without either pays for one pass over its nodes.
    fn geometry_ids(&self) -> Vec<Option<u32>> {
        /// A node's geometry: its transform's bits, then the shape, or the blend and the
        /// geometry ids of its operands. `Debug` prints every `f32` exactly (the shortest
        /// string that reads back as the same value), so equal strings are equal shapes.
        #[derive(PartialEq, Eq, Hash)]
        enum Key {
            Primitive([u32; 8], String),
            Blend([u32; 8], BlendOp, u32, SmoothKernel, [Option<u32>; 2]),
            Modifier([u32; 8], String, Option<u32>),
        }
        // Children precede their parents, so one pass from the end marks every node under
        // a subtraction or xor.
        let mut compared = vec![false; self.nodes.len()];
        for (i, node) in self.nodes.iter().enumerate().rev() {
            match node.kind {
                NodeKind::Blend { blend, a, b } => {
                    let compares = matches!(blend.op, BlendOp::Subtraction | BlendOp::SmoothSubtraction | BlendOp::Xor);
                    if compares || compared[i] {
                        compared[a.index()] = true;
                        compared[b.index()] = true;
                    }
                }
                NodeKind::Modifier { child, .. } if compared[i] => compared[child.index()] = true,
                _ => {}
            }
        }
        let mut ids: FxHashMap<Key, u32> = FxHashMap::default();
        let mut out = Vec::with_capacity(self.nodes.len());
        for (node, &compared) in self.nodes.iter().zip(&compared) {
            if !compared {
                out.push(None);
                continue;
            }
            let t = &node.transform;
            let mut bits = [0u32; 8];
            for (b, v) in
                bits.iter_mut().zip(t.translation.to_array().into_iter().chain([t.scale]).chain(t.rotation.to_array()))
            {
                *b = v.to_bits();
            }
            let key = match node.kind {
                NodeKind::Primitive { shape, .. } => Key::Primitive(bits, format!("{shape:?}")),
                NodeKind::Blend { blend, a, b } => {
                    Key::Blend(bits, blend.op, blend.k.to_bits(), blend.kernel, [out[a.index()], out[b.index()]])
                }
                NodeKind::Modifier { modifier, child } => {
                    Key::Modifier(bits, format!("{modifier:?}"), out[child.index()])
                }
            };
            let next = ids.len() as u32;
            out.push(Some(*ids.entry(key).or_insert(next)));
        }
        out
    }

    /// The bounding sphere of everything drawn, in world space.
    pub fn bounds(&self) -> Bounds {
        self.roots_bounds(&self.node_bounds())
    }

    /// The bounding sphere of the roots, from the bounds of every node
    /// ([`Scene::node_bounds`]).
    pub(crate) fn roots_bounds(&self, node_bounds: &[Bounds]) -> Bounds {
        self.roots.iter().map(|r| node_bounds[r.index()]).reduce(|a, b| a.union(&b)).unwrap_or(Bounds::EMPTY)
    }
}
