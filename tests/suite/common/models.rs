//! Seeded scenes of the size and structure that real SDF models have, for the tests,
//! `benches/regions.rs` and `examples/large.rs` (which include this file): molecule-like
//! random walks of blended spheres, and forest-like trees of rounded boxes, cylinders and
//! blobs.

use glam::{Quat, Vec3};
use sdfmarch::scene::{Blend, Camera, Material, NodeId, Primitive, RenderSettings, Scene, Transform};

/// How a model's parts are joined: the same shapes each way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Joined {
    /// One left-deep chain of smooth unions, in the order the parts were made.
    Chain,
    /// One balanced tree of smooth unions.
    Tree,
    /// Every part a root of its own: their hard union.
    Roots,
}

impl Joined {
    /// Every way, in order.
    pub const ALL: [Joined; 3] = [Joined::Chain, Joined::Tree, Joined::Roots];
}

/// splitmix64: a deterministic, dependency-free source of a model's randomness, so that a
/// seed names a scene on every machine.
pub struct Seeded(u64);

impl Seeded {
    /// The generator of `seed`.
    pub fn new(seed: u64) -> Self {
        Seeded(seed)
    }
    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
    /// Uniform in the box of half extents `h` about the origin.
    pub fn in_box(&mut self, h: Vec3) -> Vec3 {
        Vec3::new(self.range(-h.x, h.x), self.range(-h.y, h.y), self.range(-h.z, h.z))
    }
    /// A unit vector, uniform on the sphere.
    pub fn direction(&mut self) -> Vec3 {
        loop {
            let v = self.in_box(Vec3::ONE);
            if (1e-3..=1.0).contains(&v.length_squared()) {
                return v.normalize();
            }
        }
    }
    /// A rotation, uniform enough for a model: `angle` radians at most about a random axis.
    pub fn rotation(&mut self, angle: f32) -> Quat {
        Quat::from_axis_angle(self.direction(), self.range(-angle, angle))
    }
}

/// The molecule-like model's box: half extents of its 2 x 2 x 2.2 volume.
pub const MOLECULE_BOX: Vec3 = Vec3::new(1.0, 1.0, 1.1);

/// The spheres of a molecule-like model: `n` of them in random walks (chains of 40,
/// each step 1.3 radii, so that neighbours overlap, turning gently and reflected at the
/// walls) through [`MOLECULE_BOX`], each chain starting near an earlier sphere two times
/// in three (clusters) and anywhere in the box else. The radius is 0.032 at 1001 spheres
/// and shrinks as `n^(-1/3)`, so that every size fills the box alike. Returns the centres,
/// the radius and the smooth unions' `k` (quadratic, a fifth of the radius: the blend
/// reaches `4 k`, within a neighbour's overlap).
pub fn molecule_spheres(n: usize, seed: u64) -> (Vec<Vec3>, f32, f32) {
    let r = 0.032 * (1001.0 / n as f32).cbrt();
    let mut rng = Seeded::new(seed);
    let mut centres: Vec<Vec3> = Vec::with_capacity(n);
    let inner = MOLECULE_BOX - Vec3::splat(r);
    let mut at = rng.in_box(inner);
    let mut dir = rng.direction();
    for i in 0..n {
        if i % 40 == 0 && i > 0 {
            at = if rng.unit() < 2.0 / 3.0 {
                let near = centres[(rng.unit() * centres.len() as f32) as usize % centres.len()];
                (near + rng.direction() * 6.0 * r).clamp(-inner, inner)
            } else {
                rng.in_box(inner)
            };
            dir = rng.direction();
        } else if i > 0 {
            dir = (dir + rng.direction() * 0.6).normalize();
            let mut next = at + dir * 1.3 * r;
            for a in 0..3 {
                if next[a].abs() > inner[a] {
                    dir[a] = -dir[a];
                    next[a] = at[a] + dir[a] * 1.3 * r;
                }
            }
            at = next.clamp(-inner, inner);
        }
        centres.push(at);
    }
    (centres, r, r * 0.2)
}

/// The molecule-like model of `n` spheres ([`molecule_spheres`]), joined `how`.
pub fn molecule(n: usize, seed: u64, how: Joined) -> Scene {
    let (centres, r, k) = molecule_spheres(n, seed);
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::new(0.8, 0.3, 0.2))).expect("material");
    let spheres = centres
        .iter()
        .map(|&c| {
            let id = s.add_primitive(Primitive::Sphere { radius: r }, m).expect("sphere");
            s.set_transform(id, Transform::from_translation(c)).expect("transform");
            id
        })
        .collect();
    join(&mut s, spheres, |_| Blend::smooth_union(k), how);
    s
}

/// The molecule's spheres as Fidget's harness reads them (`../shared/peers/`, scene f):
/// a line `k K` with Fidget's smooth-min thickness (four times ours: the same function),
/// then `x y z r` a line, in chain order.
pub fn molecule_fidget_file(n: usize, seed: u64) -> String {
    let (centres, r, k) = molecule_spheres(n, seed);
    let mut text = format!("k {}\n", 4.0 * k);
    for c in centres {
        text += &format!("{} {} {} {r}\n", c.x, c.y, c.z);
    }
    text
}

/// A forest-like model of `trees` trees on a square of ground plates, about 9 primitives a
/// tree: each a trunk (a rounded cylinder, leaning a little), two branches (rounded boxes,
/// rotated) hard-unioned to it, and a canopy of five blobs (spheres and rounded boxes)
/// smooth-unioned together and with the wood; the trees and the plates joined `how`, with
/// smooth unions of k = 0.0125 (hard ones for every fifth tree of a chain or tree).
pub fn forest(trees: usize, seed: u64, how: Joined) -> Scene {
    let mut rng = Seeded::new(seed);
    let mut s = Scene::new();
    let bark = s.add_material(Material::new(Vec3::new(0.4, 0.25, 0.1))).expect("material");
    let leaf = s.add_material(Material::new(Vec3::new(0.2, 0.6, 0.2))).expect("material");
    let ground = s.add_material(Material::new(Vec3::new(0.5, 0.45, 0.35))).expect("material");
    let side = (trees as f32).sqrt().ceil() as usize;
    let pitch = 2.0 / side as f32;
    let scale = pitch / 0.5;
    let smooth = Blend::smooth_union(0.0125 * scale);
    let mut parts = Vec::new();
    let place = |s: &mut Scene, id: NodeId, t: Transform| s.set_transform(id, t).expect("transform");
    // Ground plates, one per four trees, each tilted a little.
    for i in 0..side.div_ceil(2).pow(2) {
        let (gx, gz) = ((i % side.div_ceil(2)) as f32, (i / side.div_ceil(2)) as f32);
        let half = Vec3::new(pitch * 0.98, 0.02 * scale, pitch * 0.98);
        let id =
            s.add_primitive(Primitive::RoundBox { half_extents: half, radius: 0.01 * scale }, ground).expect("plate");
        let at = Vec3::new(-1.0 + (2.0 * gx + 1.0) * pitch, -0.02 * scale, -1.0 + (2.0 * gz + 1.0) * pitch);
        place(&mut s, id, Transform { translation: at, rotation: rng.rotation(0.03), scale: 1.0 });
        parts.push(id);
    }
    for t in 0..trees {
        let base = Vec3::new(-1.0 + ((t % side) as f32 + 0.5) * pitch, 0.0, -1.0 + ((t / side) as f32 + 0.5) * pitch)
            + Vec3::new(rng.range(-0.1, 0.1), 0.0, rng.range(-0.1, 0.1)) * pitch;
        let height = rng.range(0.25, 0.4) * scale;
        let trunk_shape =
            Primitive::RoundedCylinder { half_height: height * 0.5, radius: 0.02 * scale, rounding: 0.005 * scale };
        let trunk = s.add_primitive(trunk_shape, bark).expect("trunk");
        let lean = rng.rotation(0.08);
        place(
            &mut s,
            trunk,
            Transform { translation: base + lean * Vec3::Y * height * 0.5, rotation: lean, scale: 1.0 },
        );
        let mut wood = trunk;
        for b in 0..2 {
            let half = Vec3::new(0.07, 0.008, 0.008) * scale;
            let branch = s.add_primitive(Primitive::RoundBox { half_extents: half, radius: 0.004 * scale }, bark);
            let branch = branch.expect("branch");
            let turn = Quat::from_rotation_y(rng.range(0.0, std::f32::consts::TAU)) * Quat::from_rotation_z(0.6);
            let at = base + lean * Vec3::Y * height * (0.55 + 0.2 * b as f32) + turn * Vec3::X * half.x;
            place(&mut s, branch, Transform { translation: at, rotation: turn, scale: 1.0 });
            wood = s.add_blend(Blend::union(), wood, branch).expect("blend");
        }
        let crown = base + lean * Vec3::Y * height;
        let mut canopy = None;
        for _ in 0..5 {
            let r = rng.range(0.05, 0.09) * scale;
            let shape = if rng.unit() < 0.5 {
                Primitive::Sphere { radius: r }
            } else {
                Primitive::RoundBox { half_extents: Vec3::splat(r * 0.8), radius: r * 0.3 }
            };
            let blob = s.add_primitive(shape, leaf).expect("blob");
            let at = crown + rng.in_box(Vec3::new(0.08, 0.05, 0.08) * scale);
            place(&mut s, blob, Transform { translation: at, rotation: rng.rotation(1.5), scale: 1.0 });
            canopy = Some(match canopy {
                None => blob,
                Some(c) => s.add_blend(Blend::smooth_union(0.02 * scale), c, blob).expect("blend"),
            });
        }
        let canopy = canopy.expect("five blobs");
        let tree = s.add_blend(smooth, wood, canopy).expect("blend");
        parts.push(tree);
    }
    // Every fifth blend of a chain or a tree is hard.
    join(&mut s, parts, |i| if i % 5 == 4 { Blend::union() } else { smooth }, how);
    s
}

/// `parts` joined `how`: as roots, or in a chain or a balanced tree whose `i`-th blend (in
/// the order they are made) is `blend(i)`.
pub fn join(s: &mut Scene, parts: Vec<NodeId>, blend: impl Fn(usize) -> Blend, how: Joined) {
    let mut made = 0;
    let mut add = |s: &mut Scene, a: NodeId, b: NodeId| {
        made += 1;
        s.add_blend(blend(made - 1), a, b).expect("blend")
    };
    match how {
        Joined::Roots => parts.into_iter().for_each(|p| s.add_root(p).expect("root")),
        Joined::Chain => {
            let root = parts[1..].iter().fold(parts[0], |acc, &p| add(s, acc, p));
            s.add_root(root).expect("root");
        }
        Joined::Tree => {
            let mut level = parts;
            while level.len() > 1 {
                level = level.chunks(2).map(|pair| if let [a, b] = pair { add(s, *a, *b) } else { pair[0] }).collect();
            }
            s.add_root(level[0]).expect("root");
        }
    }
}

/// The molecule's view, as the pruning's targets are measured: orthographic down -z over
/// the box, depth only, `size`².
pub fn molecule_view(size: u32) -> (Camera, RenderSettings) {
    let camera = Camera::orthographic(Vec3::new(0.0, 0.0, 1.2), Vec3::ZERO, 2.4);
    let settings =
        RenderSettings { width: size, height: size, shading: false, max_distance: 2.4, ..Default::default() };
    (camera, settings)
}

/// The forest's view: perspective, from above one corner, depth only, `size`².
pub fn forest_view(size: u32) -> (Camera, RenderSettings) {
    let camera = Camera::perspective_degrees(Vec3::new(-1.8, 1.4, -1.8), Vec3::new(0.0, 0.2, 0.0), 45.0);
    let settings = RenderSettings { width: size, height: size, shading: false, ..Default::default() };
    (camera, settings)
}
