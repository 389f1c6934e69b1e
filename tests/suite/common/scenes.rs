//! Scenes several test binaries build.

use glam::{Quat, Vec3};
use sdfmarch::scene::{
    Blend, BlendOp, Camera, Material, MaterialId, Modifier, NodeId, Primitive, PrimitiveKind, Scene, SmoothKernel,
    Transform,
};

use super::Rng;

/// A chain of `leaves` spheres; `balanced` gives a stack depth of log2(leaves) + 1.
pub fn tree(leaves: usize, balanced: bool) -> Scene {
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::splat(0.6))).unwrap();
    let mut level: Vec<_> = (0..leaves)
        .map(|i| {
            let id = s.add_primitive(Primitive::Sphere { radius: 0.12 }, m).unwrap();
            let a = i as f32 * 2.399;
            let p = Vec3::new(a.cos(), (i as f32 / leaves as f32) - 0.5, a.sin()) * 0.8;
            s.set_transform(id, Transform::from_translation(p)).unwrap();
            id
        })
        .collect();
    while level.len() > 1 {
        level = if balanced {
            level.chunks(2).map(|c| s.add_blend(Blend::smooth_union(0.05), c[0], c[1]).unwrap()).collect()
        } else {
            let (a, b) = (level[0], level[1]);
            let mut rest = vec![s.add_blend(Blend::union(), a, b).unwrap()];
            rest.extend_from_slice(&level[2..]);
            rest
        };
    }
    s.add_root(level[0]).unwrap();
    s
}

pub fn material(scene: &mut Scene) -> MaterialId {
    scene.add_material(Material::new(Vec3::splat(0.5))).unwrap()
}

pub fn random_transform(rng: &mut Rng) -> Transform {
    match rng.below(4) {
        0 => Transform::IDENTITY,
        _ => Transform {
            translation: Vec3::new(rng.f32(-1.0, 1.0), rng.f32(-1.0, 1.0), rng.f32(-1.0, 1.0)),
            // Unnormalised on purpose: the crate normalises on compile.
            rotation: Quat::from_xyzw(rng.f32(-1.0, 1.0), rng.f32(-1.0, 1.0), rng.f32(-1.0, 1.0), rng.f32(0.1, 2.0)),
            scale: rng.f32(0.5, 2.0),
        },
    }
}

pub fn random_shape(rng: &mut Rng, with_plane: bool) -> Primitive {
    let v = |rng: &mut Rng, lo, hi| Vec3::new(rng.f32(lo, hi), rng.f32(lo, hi), rng.f32(lo, hi));
    match rng.below(if with_plane { 6 } else { 5 }) {
        0 => Primitive::Sphere { radius: rng.f32(0.2, 1.0) },
        1 => Primitive::Box { half_extents: v(rng, 0.1, 0.8) },
        2 => {
            let h = v(rng, 0.2, 0.8);
            Primitive::RoundBox { half_extents: h, radius: h.min_element() * rng.f32(0.0, 1.0) }
        }
        3 => Primitive::Torus { major_radius: rng.f32(0.3, 0.9), minor_radius: rng.f32(0.05, 0.3) },
        4 => Primitive::Capsule { a: v(rng, -0.6, 0.6), b: v(rng, -0.6, 0.6), radius: rng.f32(0.05, 0.4) },
        _ => Primitive::Plane { normal: v(rng, -1.0, 1.0) + Vec3::Y * 0.1, offset: rng.f32(-1.5, -0.5) },
    }
}

pub fn random_blend(rng: &mut Rng) -> Blend {
    let op = BlendOp::ALL[rng.below(BlendOp::ALL.len())];
    let kernel = SmoothKernel::ALL[rng.below(SmoothKernel::ALL.len())];
    let k = if op.is_smooth() && rng.below(5) > 0 { rng.f32(0.05, 0.5) } else { 0.0 };
    super::blend(op, k, kernel)
}

/// A random DAG: leaves with random transforms, blends of random earlier nodes (so subtrees
/// are shared, and deep on either side), and one to three roots.
pub fn random_scene(rng: &mut Rng, leaves: usize, blends: usize, with_plane: bool) -> Scene {
    random_dag(rng, leaves, blends, with_plane, false)
}

/// [`random_scene`] with modifiers: about one in three of its inner nodes a random
/// modifier of a recent node (onions of onions among them), under a random transform.
pub fn random_modified_scene(rng: &mut Rng, leaves: usize, inner: usize, with_plane: bool) -> Scene {
    random_dag(rng, leaves, inner, with_plane, true)
}

/// A random modifier of `child`, its parameter up to about a leaf's size; three in nine
/// move points alone: a mirror, a repeat along one or two axes of two or three copies as
/// far apart as 0.6 to 2.5 times the child's bounding radius (so that the child often
/// reaches past its cell), a polar repeat of two to seven, or an elongation along one to
/// three axes by up to the child's bounding radius; two in nine are warps: a twist, a
/// bend (up to four radians of turn over how far the child reaches from the frame's
/// origin, either way) or a displacement (up to a fifth of the child's radius, up to 20
/// waves across it).
pub fn random_modifier(rng: &mut Rng, scene: &Scene, child: NodeId) -> Modifier {
    let bounds = scene.node_bounds()[child.index()];
    let radius = bounds.radius.clamp(0.1, 10.0);
    // A turn's rate over how far the child reaches from the frame's origin: its stretch
    // stays under 5, within `MAX_STRETCH`; a child without bounds is not turned.
    let reach = bounds.center.length() + bounds.radius;
    match rng.below(9) {
        7 if !reach.is_finite() => Modifier::Round { radius: rng.f32(0.0, 0.3) },
        7 if rng.below(2) == 0 => Modifier::Twist { rate: rng.f32(-4.0 / reach, 4.0 / reach) },
        7 => Modifier::Bend { rate: rng.f32(-4.0 / reach, 4.0 / reach) },
        8 => Modifier::Displace { amplitude: rng.f32(0.0, 0.2 * radius), frequency: rng.f32(0.0, 20.0 / radius) },
        0 | 1 => Modifier::Round { radius: rng.f32(0.0, 0.3) },
        2 | 3 => Modifier::Onion { thickness: rng.f32(0.01, 0.2) },
        4 if rng.below(2) == 0 => Modifier::Mirror { axes: std::array::from_fn(|a| a == 0 || rng.below(2) == 0) },
        4 => Modifier::Polar { count: 2 + rng.below(6) as u32 },
        6 => {
            let extent = std::array::from_fn(|a| if a == 0 || rng.below(2) == 0 { rng.f32(0.0, radius) } else { 0.0 });
            Modifier::Elongate { extent: Vec3::from_array(extent) }
        }
        _ => {
            let mut counts = [1; 3];
            for _ in 0..2 {
                counts[rng.below(3)] = 2 + rng.below(2) as u32;
            }
            let spacing = std::array::from_fn(|_| rng.f32(0.6 * radius, 2.5 * radius));
            Modifier::Repeat { spacing: Vec3::from_array(spacing), counts }
        }
    }
}

fn random_dag(rng: &mut Rng, leaves: usize, inner: usize, with_plane: bool, modifiers: bool) -> Scene {
    let mut scene = Scene::new();
    let m = [material(&mut scene), material(&mut scene)];
    let mut ids = Vec::new();
    for _ in 0..leaves {
        let id = scene.add_primitive(random_shape(rng, with_plane), m[rng.below(2)]).unwrap();
        scene.set_transform(id, random_transform(rng)).unwrap();
        ids.push(id);
    }
    for _ in 0..inner {
        // Favour recent nodes, so chains grow deep.
        let pick = |rng: &mut Rng| ids[ids.len() - 1 - rng.below(ids.len().min(4))];
        let id = if modifiers && rng.below(3) == 0 {
            let child = pick(rng);
            let modifier = random_modifier(rng, &scene, child);
            scene.add_modifier(modifier, child).unwrap()
        } else {
            let (a, b) = (pick(rng), pick(rng));
            scene.add_blend(random_blend(rng), a, b).unwrap()
        };
        scene.set_transform(id, random_transform(rng)).unwrap();
        ids.push(id);
    }
    scene.add_root(*ids.last().unwrap()).unwrap();
    for _ in 0..rng.below(3) {
        scene.add_root(ids[rng.below(ids.len())]).unwrap();
    }
    scene
}

/// Parameter sets per kind, including the edge cases that validation allows.
pub fn primitive_cases(kind: PrimitiveKind) -> Vec<Primitive> {
    use std::f32::consts::PI;
    let v = Vec3::new;
    match kind {
        PrimitiveKind::Sphere => vec![Primitive::Sphere { radius: 1.25 }, Primitive::Sphere { radius: 0.0 }],
        PrimitiveKind::Box => {
            vec![Primitive::Box { half_extents: v(1.0, 0.5, 0.75) }, Primitive::Box { half_extents: v(0.3, 1.7, 0.0) }]
        }
        PrimitiveKind::RoundBox => vec![
            Primitive::RoundBox { half_extents: v(1.0, 0.5, 0.75), radius: 0.2 },
            Primitive::RoundBox { half_extents: v(0.6, 0.6, 1.1), radius: 0.6 },
        ],
        PrimitiveKind::BoxFrame => vec![
            Primitive::BoxFrame { half_extents: v(1.0, 0.75, 0.5), thickness: 0.1 },
            Primitive::BoxFrame { half_extents: v(0.8, 1.2, 0.6), thickness: 0.35 },
        ],
        PrimitiveKind::Torus => vec![
            Primitive::Torus { major_radius: 1.0, minor_radius: 0.3 },
            Primitive::Torus { major_radius: 0.4, minor_radius: 0.6 },
        ],
        PrimitiveKind::CappedTorus => vec![
            Primitive::CappedTorus { major_radius: 1.0, minor_radius: 0.25, half_angle: 1.0 },
            Primitive::CappedTorus { major_radius: 0.8, minor_radius: 0.2, half_angle: 2.5 },
            Primitive::CappedTorus { major_radius: 1.2, minor_radius: 0.1, half_angle: 0.3 },
            Primitive::CappedTorus { major_radius: 1.0, minor_radius: 0.3, half_angle: PI },
        ],
        PrimitiveKind::Capsule => vec![
            Primitive::Capsule { a: v(-0.5, -0.25, 0.3), b: v(0.75, 0.5, -0.2), radius: 0.4 },
            Primitive::Capsule { a: v(0.2, 0.1, 0.0), b: v(0.2, 0.1, 0.0), radius: 0.5 },
        ],
        PrimitiveKind::VerticalCapsule => vec![
            Primitive::VerticalCapsule { half_height: 0.75, radius: 0.4 },
            Primitive::VerticalCapsule { half_height: 0.0, radius: 0.5 },
        ],
        PrimitiveKind::Cylinder => vec![
            Primitive::Cylinder { half_height: 0.75, radius: 0.5 },
            Primitive::Cylinder { half_height: 0.2, radius: 1.3 },
        ],
        PrimitiveKind::RoundedCylinder => vec![
            Primitive::RoundedCylinder { half_height: 0.75, radius: 0.5, rounding: 0.1 },
            Primitive::RoundedCylinder { half_height: 0.4, radius: 1.0, rounding: 0.4 },
        ],
        PrimitiveKind::Ellipsoid => {
            vec![Primitive::Ellipsoid { radii: v(1.0, 0.5, 0.75) }, Primitive::Ellipsoid { radii: v(0.3, 1.5, 0.9) }]
        }
        PrimitiveKind::HexPrism => vec![
            Primitive::HexPrism { apothem: 0.6, half_length: 0.4 },
            Primitive::HexPrism { apothem: 0.3, half_length: 1.2 },
        ],
        PrimitiveKind::TriPrism => vec![
            Primitive::TriPrism { radius: 0.8, half_length: 0.4 },
            Primitive::TriPrism { radius: 0.5, half_length: 1.1 },
        ],
        PrimitiveKind::Cone => {
            vec![Primitive::Cone { radius: 0.5, height: 1.2 }, Primitive::Cone { radius: 1.5, height: 0.6 }]
        }
        PrimitiveKind::CappedCone => vec![
            Primitive::CappedCone { half_height: 0.6, bottom_radius: 0.8, top_radius: 0.3 },
            Primitive::CappedCone { half_height: 0.5, bottom_radius: 0.2, top_radius: 0.9 },
            Primitive::CappedCone { half_height: 0.7, bottom_radius: 0.0, top_radius: 0.6 },
            Primitive::CappedCone { half_height: 0.7, bottom_radius: 0.5, top_radius: 0.5 },
        ],
        PrimitiveKind::Plane => vec![
            Primitive::Plane { normal: v(0.0, 1.0, 0.0), offset: 0.5 },
            Primitive::Plane { normal: v(1.0, -2.0, 0.5), offset: -0.3 },
        ],
        other => unimplemented!("no cases for {other:?}"),
    }
}

/// A sphere and a box, the box moved aside, in a smooth union: both of one material, or
/// each of its own when `materials` is 2.
pub fn blob(materials: usize) -> Scene {
    let mut scene = Scene::new();
    let ms: Vec<_> = (0..materials)
        .map(|i| scene.add_material(Material::new(Vec3::new(0.8, 0.3 + 0.4 * i as f32, 0.2))).unwrap())
        .collect();
    let a = scene.add_primitive(Primitive::Sphere { radius: 0.6 }, ms[0]).unwrap();
    let b = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.4) }, ms[materials - 1]).unwrap();
    scene.set_transform(b, Transform::from_translation(Vec3::new(0.5, 0.2, 0.0))).unwrap();
    let u = scene.add_blend(Blend::smooth_union(0.2), a, b).unwrap();
    scene.add_root(u).unwrap();
    scene
}

/// A shape of `kind` about a unit across, its parameters away from any degenerate case.
pub fn sample_primitive(kind: PrimitiveKind) -> Primitive {
    match kind {
        PrimitiveKind::Sphere => Primitive::Sphere { radius: 0.8 },
        PrimitiveKind::Box => Primitive::Box { half_extents: Vec3::new(0.7, 0.5, 0.6) },
        PrimitiveKind::RoundBox => Primitive::RoundBox { half_extents: Vec3::new(0.7, 0.5, 0.6), radius: 0.15 },
        PrimitiveKind::BoxFrame => Primitive::BoxFrame { half_extents: Vec3::splat(0.7), thickness: 0.08 },
        PrimitiveKind::Torus => Primitive::Torus { major_radius: 0.7, minor_radius: 0.2 },
        PrimitiveKind::CappedTorus => Primitive::CappedTorus { major_radius: 0.7, minor_radius: 0.15, half_angle: 2.0 },
        PrimitiveKind::Capsule => {
            Primitive::Capsule { a: Vec3::new(-0.6, -0.3, 0.0), b: Vec3::new(0.5, 0.4, 0.1), radius: 0.25 }
        }
        PrimitiveKind::VerticalCapsule => Primitive::VerticalCapsule { half_height: 0.5, radius: 0.3 },
        PrimitiveKind::Cylinder => Primitive::Cylinder { half_height: 0.6, radius: 0.5 },
        PrimitiveKind::RoundedCylinder => Primitive::RoundedCylinder { half_height: 0.6, radius: 0.5, rounding: 0.1 },
        PrimitiveKind::Ellipsoid => Primitive::Ellipsoid { radii: Vec3::new(0.9, 0.5, 0.6) },
        PrimitiveKind::HexPrism => Primitive::HexPrism { apothem: 0.6, half_length: 0.4 },
        PrimitiveKind::TriPrism => Primitive::TriPrism { radius: 0.8, half_length: 0.4 },
        PrimitiveKind::Cone => Primitive::Cone { radius: 0.5, height: 1.0 },
        PrimitiveKind::CappedCone => Primitive::CappedCone { half_height: 0.5, bottom_radius: 0.6, top_radius: 0.25 },
        PrimitiveKind::Plane => Primitive::Plane { normal: Vec3::new(0.1, 1.0, 0.2), offset: 0.3 },
        other => unimplemented!("no sample for {other:?}"),
    }
}

/// 400 roots, spheres and boxes of two materials on a grid above a ground plane, and a
/// camera that sees them at a slant: enough objects that evaluations over every object
/// walk the objects' hierarchy.
pub fn many_roots() -> (Scene, Camera) {
    let mut scene = Scene::new();
    let mats =
        [Vec3::new(0.8, 0.3, 0.2), Vec3::new(0.2, 0.5, 0.9)].map(|c| scene.add_material(Material::new(c)).unwrap());
    let ground = scene.add_primitive(Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, mats[0]).unwrap();
    scene.add_root(ground).unwrap();
    for i in 0..400 {
        let (x, z) = ((i % 20) as f32 * 0.5 - 4.75, (i / 20) as f32 * 0.5 - 4.75);
        let shape = match i % 3 {
            0 => Primitive::Box { half_extents: Vec3::new(0.15, 0.1 + 0.05 * (i % 5) as f32, 0.15) },
            _ => Primitive::Sphere { radius: 0.12 + 0.02 * (i % 4) as f32 },
        };
        let id = scene.add_primitive(shape, mats[i % 2]).unwrap();
        scene.set_transform(id, Transform::from_translation(Vec3::new(x, 0.2, z))).unwrap();
        scene.add_root(id).unwrap();
    }
    (scene, Camera::perspective_degrees(Vec3::new(3.0, 4.0, 7.0), Vec3::ZERO, 50.0))
}
