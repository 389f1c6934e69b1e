//! Cells shared by copies: an object whose root is a repeat or a mirror gets its cell
//! trees in the modifier's frame, one for each class of copies that see the same
//! neighbours, and a point looks its cell up folded into its own copy
//! (`docs/architecture.md`, Copies share their cells). `shaders/folds.wgsl` is the
//! kernel's twin of [`Tape::fold_at`].
//!
//! **Why a folded point's cell is right.** Along a repeated axis, the candidates of a
//! point whose own copy is `i` are the copies `i - m - 1..=i + m + 1` (`compile::domain`),
//! so where all of them are in the grid, the object's value is a function of the point
//! less its own copy's place alone: the same at every such copy. Those copies form one
//! class; each of the `m + 1` copies at either end, whose candidates the grid clamps,
//! is a class of its own. The candidates are numbered from the own copy, towards the
//! point's side, so each stands for the same neighbour at every copy of a class: a cell
//! tree built about one copy of the class (its *representative*), from the object's code
//! at that copy, holds the object's value, pruned, at every copy of the class. A mirror's
//! images are numbered from the point's own side (`field::unfold`), so its value and each
//! candidate's are the same at a point and at its reflections: one tree about the images
//! on the positive side of every mirrored axis stands for all.

use glam::DVec3;

use super::{InverseTransform, Tape};
use crate::real::{Real, V3, v3};
use crate::scene::{Bounds, Modifier};

/// How a fold maps one axis of the modifier's frame into its own copy's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum FoldAxis {
    /// Not folded: every copy has the point's coordinate.
    Keep,
    /// Mirrored: the image on the positive side, at the coordinate's size.
    Mirror,
    /// Repeated `spacing` apart, `half` being half the count less one; `reach` is how
    /// many cells past its own the child reaches (the candidates' `m`), and `centre` the
    /// child's centre, about which the copies are told apart (`field::unfold`).
    Repeat { spacing: f64, half: f64, reach: u32, centre: f64 },
}

impl FoldAxis {
    /// The classes of copies along the axis: one where it is not repeated, else
    /// the interior and the `m + 1` at either end, or every copy where there is no
    /// interior.
    pub(crate) fn classes(self) -> u32 {
        match self {
            FoldAxis::Repeat { half, reach, .. } => {
                let count = (2.0 * half) as u32 + 1;
                count.min(2 * reach + 3)
            }
            _ => 1,
        }
    }

    /// The class of the copy of index `own` (`0..=2 half`): the interior's, or its own
    /// where it is alone in it.
    fn class_of(self, own: u32) -> u32 {
        let FoldAxis::Repeat { half, reach, .. } = self else { return 0 };
        let (last, lo) = ((2.0 * half) as u32, reach + 1);
        if self.classes() == last + 1 {
            return own;
        }
        let hi = last - lo;
        if own < lo {
            own
        } else if own > hi {
            lo + 1 + (own - hi - 1)
        } else {
            lo
        }
    }

    /// How many copies class `class` holds: the interior's, or one.
    fn copies_of(self, class: u32) -> u32 {
        let FoldAxis::Repeat { half, reach, .. } = self else { return 1 };
        let count = (2.0 * half) as u32 + 1;
        if self.classes() < count && class == reach + 1 { count - 2 * (reach + 1) } else { 1 }
    }

    /// The index of the copy that represents class `class` ([`FoldAxis::class_of`]).
    fn representative(self, class: u32) -> u32 {
        let FoldAxis::Repeat { half, reach, .. } = self else { return 0 };
        if self.classes() == (2.0 * half) as u32 + 1 || class <= reach + 1 {
            return class;
        }
        (2.0 * half) as u32 - reach - 1 + (class - reach - 1)
    }

    /// The range of the folded coordinate over the points of class `class` within the
    /// grid, for a child within `[c - r, c + r]` along the axis: the own copy's cell about
    /// the child's centre, and past it at the grid's ends, as far as the child reaches.
    fn class_range(self, class: u32, c: f64, r: f64) -> (f64, f64) {
        match self {
            FoldAxis::Keep => (c - r, c + r),
            FoldAxis::Mirror => (0.0, c.abs() + r),
            FoldAxis::Repeat { spacing, half, .. } => {
                let own = self.representative(class);
                let cell = 0.5 * spacing;
                let (first, last) = (own == 0, own == (2.0 * half) as u32);
                (if first { c - r.max(cell) } else { c - cell }, if last { c + r.max(cell) } else { c + cell })
            }
        }
    }

    /// The range of the coordinate that every copy lies within, for a child within
    /// `[c - r, c + r]` along the axis.
    fn grid(self, c: f64, r: f64) -> (f64, f64) {
        match self {
            FoldAxis::Keep => (c - r, c + r),
            FoldAxis::Mirror => (-(c.abs() + r), c.abs() + r),
            FoldAxis::Repeat { spacing, half, .. } => (c - r - spacing * half, c + r + spacing * half),
        }
    }

    /// The coordinate `x` of the modifier's frame in its own copy's, the copy's class, and
    /// the sign that takes the folded coordinate back (a mirror's, where `x` is negative).
    /// The own copy is found as `field::unfold`'s repeat finds it.
    #[inline(always)]
    fn fold<T: Real>(self, x: T) -> (T, u32, T) {
        match self {
            FoldAxis::Keep => (x, 0, T::ONE),
            FoldAxis::Mirror => (x.abs(), 0, if x >= T::ZERO { T::ONE } else { -T::ONE }),
            FoldAxis::Repeat { spacing, half, .. } => {
                let (own, spacing, half) = (self.own(x), T::of(spacing), T::of(half));
                (x - spacing * (own - half), self.class_of(own.f64() as u32), T::ONE)
            }
        }
    }

    /// The index of the copy that coordinate `x` of a repeated axis is in (`0..=2 half`),
    /// as `field::unfold`'s repeat finds it; 0 on an axis that does not repeat.
    #[inline(always)]
    pub(crate) fn own<T: Real>(self, x: T) -> T {
        let FoldAxis::Repeat { spacing, half, centre, .. } = self else { return T::ZERO };
        let (spacing, half) = (T::of(spacing), T::of(half));
        ((x - T::of(centre)) / spacing + half + T::of(0.5)).floor().clamp(T::ZERO, half + half)
    }

    /// The coordinate of the modifier's frame whose fold is `q` in the copy that
    /// represents class `class`.
    fn unfold(self, class: u32, q: f64) -> f64 {
        match self {
            FoldAxis::Repeat { spacing, half, .. } => q + spacing * (self.representative(class) as f64 - half.max(0.0)),
            _ => q,
        }
    }
}

/// One class's cell tree: its root in [`Tape::cells`] and its cube in the modifier's
/// frame, folded (centre and half side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FoldTree {
    pub root: u32,
    pub centre: DVec3,
    pub half: f64,
}

/// The fold of an object whose root is a repeat or a mirror: the step that maps a world
/// point into the modifier's frame (its first copy's, [`Tape::domains`]), each axis's
/// fold, the box that holds every copy in that frame, and one tree per class, the class
/// along x varying fastest.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Fold {
    pub stage: u32,
    pub axes: [FoldAxis; 3],
    pub grid: [DVec3; 2],
    pub trees: Vec<FoldTree>,
    /// The child's bounding sphere in the modifier's frame, and how far every other
    /// copy's lies from a point of a copy's own cell there (`cpu::clip`): half the
    /// spacing less the radius, the least over the repeated axes, where it is positive
    /// and nothing is mirrored; else 0, and rays are not clipped to the copies.
    pub child: Bounds,
    pub clear: f64,
}

/// Where a point lies for its object's fold.
pub(crate) enum FoldAt<T> {
    /// In the cube of tree `tree`, at `u` in the cube's units (`-1..=1`), with the signs
    /// that take the folded point back to the point's side of each mirror.
    Cube {
        tree: usize,
        u: [T; 3],
        #[cfg_attr(not(feature = "cpu"), expect(dead_code, reason = "only the CPU path's steps take a ball's reach"))]
        sign: V3<T>,
    },
    /// Outside its class's cube, so outside every copy's bounds: the object's value is
    /// at least this, the distance to the box of every copy over the object's stretch;
    /// minus infinity inside that box, where only `f32` rounding puts a point.
    Outside(T),
}

impl Fold {
    /// A fold of nothing, left where one is taken out of its table.
    pub(crate) const NONE: Fold = Fold {
        stage: 0,
        axes: [FoldAxis::Keep; 3],
        grid: [DVec3::ZERO; 2],
        trees: Vec::new(),
        child: Bounds::EMPTY,
        clear: 0.0,
    };

    /// The fold of `modifier`, the root of its object, whose child lies within `child`
    /// in the modifier's frame and whose first copy's step is `stage`; `None` where it
    /// would not share cells: a modifier that is not a repeat or a mirror, copies without
    /// end (whose object has no bounds, and no cells), a child without bounds, or no
    /// fewer classes than copies.
    pub(crate) fn of(modifier: &Modifier, child: Bounds, stage: u32) -> Option<Fold> {
        if child.is_infinite() || child.is_empty() {
            return None;
        }
        let (axes, copies): ([FoldAxis; 3], u64) = match *modifier {
            Modifier::Mirror { axes } => {
                let fold = axes.map(|m| if m { FoldAxis::Mirror } else { FoldAxis::Keep });
                (fold, 1 << axes.iter().filter(|&&m| m).count())
            }
            Modifier::Repeat { spacing, counts } if !counts.contains(&0) => {
                let spacing = spacing.as_dvec3().to_array();
                let fold = std::array::from_fn(|a| match counts[a] {
                    1 => FoldAxis::Keep,
                    n => FoldAxis::Repeat {
                        spacing: spacing[a],
                        half: (n as f64 - 1.0) / 2.0,
                        // As `compile::domain` counts its candidates.
                        reach: super::domain::cells_past(child.radius, spacing[a]).min(n as f64 - 1.0) as u32,
                        centre: child.center[a],
                    },
                });
                (fold, counts.iter().map(|&n| u64::from(n)).product())
            }
            _ => return None,
        };
        let classes: u32 = axes.iter().map(|a| a.classes()).product();
        if u64::from(classes) >= copies {
            return None;
        }
        let (c, r) = (child.center, child.radius);
        let range = |a: usize| axes[a].grid(c[a], r);
        let grid = [DVec3::new(range(0).0, range(1).0, range(2).0), DVec3::new(range(0).1, range(1).1, range(2).1)];
        let trees = (0..classes)
            .map(|t| {
                let class = Fold::class_tuple(&axes, t);
                let (lo, hi): (Vec<f64>, Vec<f64>) = (0..3).map(|a| axes[a].class_range(class[a], c[a], r)).unzip();
                let (lo, hi) = (DVec3::from_slice(&lo), DVec3::from_slice(&hi));
                FoldTree { root: u32::MAX, centre: (lo + hi) * 0.5, half: ((hi - lo) * 0.5).max_element() }
            })
            .collect();
        let clear = axes.iter().try_fold(f64::INFINITY, |least, a| match *a {
            FoldAxis::Keep => Some(least),
            FoldAxis::Mirror => None,
            FoldAxis::Repeat { spacing, .. } => Some(least.min(0.5 * spacing - r)),
        });
        let clear = clear.filter(|c| c.is_finite() && *c > 0.0).unwrap_or(0.0);
        Some(Fold { stage, axes, grid, trees, child, clear })
    }

    /// The class along each axis of tree `t`.
    fn class_tuple(axes: &[FoldAxis; 3], t: u32) -> [u32; 3] {
        let (nx, ny) = (axes[0].classes(), axes[1].classes());
        [t % nx, t / nx % ny, t / (nx * ny)]
    }

    /// How far, in the modifier's frame, tree `t`'s cube point `q` lies from the own cell
    /// of its class's copies, along the axes whose class holds several copies. The tree is
    /// pruned about one copy of the class, and the object's value at `q` is the same at
    /// every copy only within that cell: past it the point's own copy is another, which
    /// may see the grid's end at the representative and not at the others. The value at
    /// `q` is 1-Lipschitz, so it lies within twice this gap of the representative's at
    /// every copy of the class (through `q` clamped into the cell, where they agree).
    pub(crate) fn class_gap(&self, t: usize, q: DVec3) -> f64 {
        let class = Fold::class_tuple(&self.axes, t as u32);
        let gap = |a: usize| match self.axes[a] {
            FoldAxis::Repeat { spacing, centre, .. } if self.axes[a].copies_of(class[a]) > 1 => {
                ((q[a] - centre).abs() - 0.5 * spacing).max(0.0)
            }
            _ => 0.0,
        };
        DVec3::new(gap(0), gap(1), gap(2)).length()
    }

    /// The world point of tree `t`'s cube point `q` (in the modifier's frame, folded), at
    /// the copy that represents its class, where the compile prunes its cells; `to_frame`
    /// is the fold's step's map into the modifier's frame.
    pub(crate) fn world_point(&self, to_frame: &InverseTransform, t: usize, q: DVec3) -> DVec3 {
        let class = Fold::class_tuple(&self.axes, t as u32);
        let x = DVec3::from_array(std::array::from_fn(|a| self.axes[a].unfold(class[a], q[a])));
        to_frame.matrix.inverse() * (x - to_frame.offset)
    }
}

impl Tape {
    /// Where `p` lies for the fold `fold` of an object whose lower bound divides by
    /// `inv_stretch`: the point moved into the modifier's frame by the fold's step, each
    /// axis folded into the point's own copy, and that point in its class's tree's cube
    /// (`1 / half` rounded once in `T`, as the kernel packs it); or, outside that cube, the
    /// bound from the box of every copy. `fold_code` in `shaders/folds.wgsl` is the twin.
    #[inline(always)]
    pub(crate) fn fold_at<T: Real>(&self, fold: &Fold, inv_stretch: T, p: V3<T>) -> FoldAt<T> {
        let to_frame = &self.domains[fold.stage as usize].to_frame;
        let x = to_frame.apply(p);
        let (fx, fy, fz) = (fold.axes[0].fold(x.x), fold.axes[1].fold(x.y), fold.axes[2].fold(x.z));
        let (nx, ny) = (fold.axes[0].classes(), fold.axes[1].classes());
        let tree = (fx.1 + nx * (fy.1 + ny * fz.1)) as usize;
        let t = &fold.trees[tree];
        let c = |v: DVec3| v3(T::of(v.x), T::of(v.y), T::of(v.z));
        let u = (v3(fx.0, fy.0, fz.0) - c(t.centre)) * T::of(1.0 / t.half);
        if u.x.abs() > T::ONE || u.y.abs() > T::ONE || u.z.abs() > T::ONE {
            let (lo, hi) = (c(fold.grid[0]), c(fold.grid[1]));
            let out = |lo: T, x: T, hi: T| (lo - x).max(x - hi).max(T::ZERO);
            let gap = v3(out(lo.x, x.x, hi.x), out(lo.y, x.y, hi.y), out(lo.z, x.z, hi.z));
            // A point in the box that rounding put past its cube's face has no bound.
            let gap = gap.length();
            return FoldAt::Outside(if gap > T::ZERO {
                gap * T::of(to_frame.scale) * inv_stretch
            } else {
                -T::INFINITY
            });
        }
        FoldAt::Cube { tree, u: [u.x, u.y, u.z], sign: v3(fx.2, fy.2, fz.2) }
    }

    /// The world vector of `e`, a vector of the fold's modifier frame in frame units, folded
    /// (`sign` takes it back to the point's side of each mirror): `scale^2` times the
    /// transpose of the step's map (rotation over scale).
    #[cfg(feature = "cpu")]
    #[inline(always)]
    pub(crate) fn fold_vector<T: Real>(&self, fold: &Fold, e: V3<T>, sign: V3<T>) -> V3<T> {
        let e = e.mul_v(sign);
        let t = &self.domains[fold.stage as usize].to_frame;
        let m = t.matrix;
        let row = |r: usize| v3(T::of(m.col(0)[r]), T::of(m.col(1)[r]), T::of(m.col(2)[r]));
        let s = T::of(t.scale);
        (row(0) * e.x + row(1) * e.y + row(2) * e.z) * (s * s)
    }
}

#[cfg(all(test, feature = "cpu"))]
mod tests {
    use glam::{DVec3, Vec3};

    use super::FoldAxis;
    use crate::compile::Tape;
    use crate::compile::cells::CELL_DEPTH;
    use crate::cpu::{eval, v3};
    use crate::scene::{Blend, Material, Modifier, Primitive, Scene, Transform};

    /// A leaf's bound holds at its centre at every copy of its class, where the march
    /// takes it for the value over a ball about that centre (`ball_reach`), not only at
    /// the copy its tree was pruned about: checked against the whole tape's value there.
    /// The child, two spheres far apart in y and x, makes the tree's cube twenty times
    /// wider than a copy's cell, so coarse leaves have their centres many copies away,
    /// where the copy that represents the interior class sees the grid's end.
    #[test]
    fn a_leaf_bounds_its_centre_at_every_copy_of_its_class() {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let mut sphere = |at: Vec3| {
            let id = s.add_primitive(Primitive::Sphere { radius: 0.1 }, m).unwrap();
            s.set_transform(id, Transform::from_translation(at)).unwrap();
            id
        };
        let (a, b) = (sphere(Vec3::new(10.3, -1.0, 0.0)), sphere(Vec3::new(-10.3, 1.0, 0.0)));
        let pair = s.add_blend(Blend::union(), a, b).unwrap();
        let row = s.add_modifier(Modifier::Repeat { spacing: Vec3::ONE, counts: [40, 1, 1] }, pair).unwrap();
        s.add_root(row).unwrap();
        let tape = Tape::compile(&s).unwrap();
        let fold = &tape.folds[tape.objects[0].fold.expect("a fold") as usize];
        let to_frame = &tape.domains[fold.stage as usize].to_frame;
        let FoldAxis::Repeat { spacing, half, reach, .. } = fold.axes[0] else { panic!("a repeat along x") };
        // The interior class, and its copies.
        let (interior, last) = (reach + 1, (2.0 * half) as u32);
        let tree = &fold.trees[interior as usize];
        let (level, mut stack, mut checked) = (4, Vec::new(), 0);
        for i in 0..1u32 << (3 * level) {
            let cell = [i & 15, (i >> 4) & 15, i >> 8];
            let at = cell.map(|c| (2 * c + 1) << (CELL_DEPTH - level - 1));
            let found = tape.leaf_of(tree.root, at).expect("a leaf");
            if !found.bound.is_finite() {
                continue;
            }
            let size = (1u32 << found.level) as f64;
            let unit = at.map(|x| ((x >> (CELL_DEPTH - found.level)) as f64 + 0.5) / size * 2.0 - 1.0);
            let q = tree.centre + DVec3::from_array(unit) * tree.half;
            for copy in interior..=last - interior {
                let x = q + DVec3::X * spacing * (copy as f64 - half);
                let w = to_frame.matrix.inverse() * (x - to_frame.offset);
                let v = eval::<f64, f64>(&tape, v3(w.x, w.y, w.z), &mut stack);
                assert!(v >= found.bound, "copy {copy}, leaf at {q}: {v} under the bound {}", found.bound);
                checked += 1;
            }
        }
        assert!(checked > 1000, "{checked} checked");
    }

    /// A point on a face between copies, whose fold `f32` may round just past its class's
    /// cube, takes no bound from the box of every copy where it lies inside that box: a
    /// child wider than its spacing is below zero there. The spacings are equal, so the
    /// interior class's cube is the copy's own cell.
    #[test]
    fn a_point_inside_every_copy_box_takes_no_bound_from_it() {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let ball = s.add_primitive(Primitive::Sphere { radius: 0.3 }, m).unwrap();
        let grid = s.add_modifier(Modifier::Repeat { spacing: Vec3::splat(0.37), counts: [9, 9, 9] }, ball).unwrap();
        s.set_transform(grid, Transform::from_translation(Vec3::new(0.123, -0.71, 0.05))).unwrap();
        s.add_root(grid).unwrap();
        let tape = Tape::compile(&s).unwrap();
        let fold = &tape.folds[tape.objects[0].fold.expect("a fold") as usize];
        let (mut stack, mut outside) = (Vec::new(), 0);
        for i in 0..20_000u32 {
            // A point on a face x = (k + 1/2) spacing, anywhere on it.
            let t = |k: u32| ((i.wrapping_mul(k) % 997) as f32 / 997.0 - 0.5) * 3.3;
            let face = ((i % 8) as f32 - 3.5) * 0.37 + 0.123;
            let p = Vec3::new(face, t(7919) - 0.71, t(104_729) + 0.05);
            if let super::FoldAt::Outside(b) = tape.fold_at(fold, 1.0f32, v3(p.x, p.y, p.z)) {
                let v = eval::<f64, f64>(&tape, v3(p.x as f64, p.y as f64, p.z as f64), &mut stack);
                assert!(f64::from(b) <= v + 1e-6, "at {p}: the bound {b} over the value {v}");
                outside += 1;
            }
        }
        assert!(outside > 0, "no point outside a cube");
    }
}
