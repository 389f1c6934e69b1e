//! The scene's bounding spheres against sampled interiors: every node's sphere, and the
//! scene's, contains every point where the naive oracle (or the node's own tape) is
//! inside.

use crate::common;
use common::Rng;
use common::naive::node_ref;
use common::scenes::{material, random_modified_scene, random_scene};

use glam::{DVec3, Vec3};
use sdfmarch::compile::Tape;
use sdfmarch::cpu::distance;
use sdfmarch::scene::{Blend, BlendOp, NodeId, NodeKind, Primitive, Scene, SmoothKernel, Transform};

/// Every node's bounding sphere (and the scene's) contains every sampled point where the
/// naive distance is <= 0: on random scenes, and on random scenes with modifiers (whose
/// surfaces lie out from their children's).
#[test]
fn bounds_contain_the_surface() {
    let mut rng = Rng::new(7);
    let mut inside_total = 0;
    for s in 0..300 {
        let (leaves, blends) = (2 + rng.below(5), 1 + rng.below(8));
        let scene = match s < 150 {
            true => random_scene(&mut rng, leaves, blends, false),
            false => random_modified_scene(&mut rng, leaves, blends, false),
        };
        let tape = Tape::compile(&scene).unwrap();
        assert_eq!(tape.bounds(), scene.bounds());
        let all = scene.node_bounds();
        let b = scene.bounds();
        if b.is_empty() {
            // Every root is a shape minus itself.
            assert!(scene.roots().iter().all(|&r| node_ref(&scene, r, DVec3::ZERO) == f64::INFINITY), "scene {s}");
            continue;
        }
        assert!(b.radius.is_finite() && b.radius > 0.0);
        for _ in 0..300 {
            let p = b.center + rng.dvec(1.2 * b.radius);
            if distance(&tape, p) <= 0.0 {
                inside_total += 1;
                assert!((p - b.center).length() <= b.radius + 1e-9, "scene {s}: {p} inside, outside {b:?}");
            }
        }
        for id in scene.node_ids() {
            let nb = all[id.index()];
            if nb.is_empty() {
                assert_eq!(node_ref(&scene, id, DVec3::ZERO), f64::INFINITY, "scene {s} node {id}: empty bounds");
                continue;
            }
            for _ in 0..200 {
                // Points in the node's parent frame, around (and beyond) its bounds.
                let p = nb.center + rng.dvec(1.2 * nb.radius);
                if node_ref(&scene, id, p) <= 0.0 {
                    assert!((p - nb.center).length() <= nb.radius + 1e-9, "scene {s} node {id}: {p} outside {nb:?}");
                }
            }
        }
    }
    assert!(inside_total > 1000, "{inside_total} interior samples");
}

/// The same scene with only `id` as its root, so that its tape is that node's distance in its parent's frame.
/// The copy's handles are its own: a scene refuses another's.
fn rooted_at(scene: &Scene, id: NodeId) -> Scene {
    let mut out = Scene::new();
    let materials: Vec<_> = scene.materials().iter().map(|m| out.add_material(*m).unwrap()).collect();
    let mut nodes = Vec::new();
    for n in scene.nodes() {
        let copy = match n.kind {
            NodeKind::Primitive { shape, material } => out.add_primitive(shape, materials[material.index()]),
            NodeKind::Blend { blend, a, b } => out.add_blend(blend, nodes[a.index()], nodes[b.index()]),
            other => unimplemented!("cannot copy {other:?}"),
        };
        nodes.push(copy.unwrap());
        out.set_transform(nodes[nodes.len() - 1], n.transform).unwrap();
    }
    out.add_root(nodes[id.index()]).unwrap();
    out
}

/// Scans shells around each node's bounding sphere (directions on a latitude-longitude grid,
/// radii from 0.3 to 2 times its radius) and checks every point where the node's own tape
/// distance is <= 0 lies inside.
fn assert_every_node_contained(scene: &Scene, what: &str) {
    let all = scene.node_bounds();
    for id in scene.node_ids() {
        let tape = Tape::compile(&rooted_at(scene, id)).unwrap();
        let b = all[id.index()];
        let (n_lat, n_lon, n_r) = (60, 120, 60);
        for i in 0..n_lat {
            let theta = std::f64::consts::PI * (i as f64 + 0.5) / n_lat as f64;
            for j in 0..n_lon {
                let phi = std::f64::consts::TAU * j as f64 / n_lon as f64;
                let u = DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
                for r in 0..n_r {
                    let rho = b.radius * (0.3 + 1.7 * r as f64 / (n_r - 1) as f64);
                    let p = b.center + u * rho;
                    if distance(&tape, p) <= 0.0 {
                        assert!(
                            rho <= b.radius + 1e-9,
                            "{what}: node {id} is inside at {p}, {rho} from the centre of {b:?}"
                        );
                    }
                }
            }
        }
    }
}

/// Smooth blends of bound primitives (tri prism, ellipsoid) stay inside their bounds: a dense scan of the tape's interior.
#[test]
fn bounds_contain_smooth_blends_of_bound_primitives() {
    let shapes = [
        Primitive::TriPrism { radius: 1.0, half_length: 0.25 },
        Primitive::Ellipsoid { radii: Vec3::new(1.0, 0.1, 0.1) },
        Primitive::Ellipsoid { radii: Vec3::new(0.2, 0.9, 0.5) },
    ];
    for shape in shapes {
        for &kernel in SmoothKernel::ALL {
            for op in [BlendOp::SmoothUnion, BlendOp::SmoothIntersection, BlendOp::SmoothSubtraction] {
                let mut scene = Scene::new();
                let m = material(&mut scene);
                let a = scene.add_primitive(shape, m).unwrap();
                // Its twin, nudged, so that the fillet runs along the corners and tips.
                let b = scene.add_primitive(shape, m).unwrap();
                scene.set_transform(b, Transform::from_translation(Vec3::new(0.02, 0.0, 0.05))).unwrap();
                let blend = scene.add_blend(Blend { op, k: 0.3, kernel }, a, b).unwrap();
                scene.set_transform(blend, Transform { scale: 1.5, ..Transform::from_translation(Vec3::X) }).unwrap();
                scene.add_root(blend).unwrap();
                assert_every_node_contained(&scene, &format!("{shape:?} {op:?} {kernel:?}"));
            }
        }
    }
}

/// Outside a node's bounding sphere its field is at least the distance to the sphere over
/// its `stretch`, which culling relies on: on chains of up to 300 smooth unions of
/// coincident and of clustered spheres (coincident operands sag the most) and on balanced
/// trees of them, for every kernel. A polynomial chain sags by at most its kernel's support
/// however long it is (`Scene::node_bounds`), and a chain of 300 coincident spheres sags
/// by nearly all of it, so its sphere is the spheres' own grown by the support: tight.
#[test]
fn smooth_chains_sag_by_at_most_their_support() {
    let mut rng = Rng::new(17);
    let (r, k) = (0.5, 0.05);
    for &kernel in SmoothKernel::ALL {
        for n in [2, 10, 300] {
            for clustered in [false, true] {
                for chain in [true, false] {
                    let mut scene = Scene::new();
                    let m = material(&mut scene);
                    let mut parts: Vec<NodeId> = (0..n)
                        .map(|_| {
                            let id = scene.add_primitive(Primitive::Sphere { radius: r as f32 }, m).unwrap();
                            let at = if clustered { rng.dvec(0.3).as_vec3() } else { Vec3::ZERO };
                            scene.set_transform(id, Transform::from_translation(at)).unwrap();
                            id
                        })
                        .collect();
                    let blend = Blend { op: BlendOp::SmoothUnion, k: k as f32, kernel };
                    while parts.len() > 1 {
                        parts = match chain {
                            true => {
                                let head = scene.add_blend(blend, parts[0], parts[1]).unwrap();
                                std::iter::once(head).chain(parts[2..].iter().copied()).collect()
                            }
                            false => parts
                                .chunks(2)
                                .map(|c| if let [a, b] = c { scene.add_blend(blend, *a, *b).unwrap() } else { c[0] })
                                .collect(),
                        };
                    }
                    scene.add_root(parts[0]).unwrap();
                    let what = format!("{kernel:?}, {n} spheres, clustered {clustered}, chain {chain}");
                    let b = scene.node_bounds()[parts[0].index()];
                    for _ in 0..400 {
                        let p = b.center + rng.dvec(3.0 * b.radius);
                        let d = node_ref(&scene, parts[0], p);
                        assert!(d >= b.lower_bound(p) - 1e-12, "{what}: {d} at {p}, under the bound of {b:?}");
                    }
                    let support = match kernel {
                        SmoothKernel::Quadratic => 4.0 * k,
                        SmoothKernel::Cubic => 6.0 * k,
                        _ => continue,
                    };
                    if chain && !clustered {
                        assert!(b.radius <= r + support + 1e-9, "{what}: {b:?}");
                        let sag = -r - node_ref(&scene, parts[0], DVec3::ZERO);
                        if n == 300 {
                            assert!(sag > 0.9 * support && sag <= support, "{what}: sags by {sag}");
                        }
                    }
                }
            }
        }
    }
}
