//! Modifiers in the viewer: the item menu puts one over a node, the outline and the
//! inspector show and edit it, the picture and the file follow, and deleting its child
//! takes the modifier with it.

use super::*;

/// The right sphere of [`two_spheres`] (unit, at x = 1.5) as an onion from the item's menu:
/// the compiled field at its centre is the shell's closed form, `|d| - t` with `d = -1`,
/// the picture still shows the sphere's outer face where the projection puts it, the
/// inspector edits the thickness, and a saved file loads back as the same document.
#[test]
fn the_item_menu_puts_a_modifier_over_a_node() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.get_by_label("sphere #1").click_secondary();
    h.run();
    click_through(&mut h, &["Modify with", "onion"]);
    let v = h.state();
    assert_eq!(v.selected, Some(vec![1]), "the modifier is selected");
    let ItemKind::Modifier { modifier, child } = &v.doc.roots[1].kind else { panic!("{:?}", v.doc.roots[1]) };
    assert_eq!(*modifier, sdfmarch::scene::ModifierKind::Onion.example());
    assert!(matches!(child.kind, ItemKind::Primitive { shape: Primitive::Sphere { radius: 1.0 }, .. }));
    // The modifier took the sphere's place: its child sits at its origin.
    assert_eq!(
        (v.doc.roots[1].transform.translation, child.transform),
        (Vec3::new(1.5, 0.0, 0.0), Transform::IDENTITY)
    );
    let thickness = 0.03;
    let at_centre: f64 = sdfmarch::cpu::distance(&v.compiled.tape, glam::DVec3::new(1.5, 0.0, 0.0));
    assert!((at_centre - (1.0 - thickness)).abs() < 1e-6, "the shell's field at its centre: {at_centre}");
    assert!(h.query_by_label("onion sphere #1").is_some(), "the outline names the modifier");
    h.get_by_role_and_label(Role::SpinButton, "thickness").set_value_accesskit(0.25);
    h.run();
    let v = h.state();
    let ItemKind::Modifier { modifier, .. } = &v.doc.roots[1].kind else { panic!("still a modifier") };
    assert_eq!(*modifier, sdfmarch::scene::Modifier::Onion { thickness: 0.25 });
    let at_centre: f64 = sdfmarch::cpu::distance(&v.compiled.tape, glam::DVec3::new(1.5, 0.0, 0.0));
    assert!((at_centre - 0.75).abs() < 1e-6, "the edited shell's field at its centre: {at_centre}");
    let saved = temp_file("onion.json", "");
    h.state_mut().save(&saved);
    let file = SceneFile::load(&saved).expect("the saved file loads");
    let back = document::Document::from_file(&file).expect("its document");
    let ItemKind::Modifier { modifier, child } = &back.roots[1].kind else { panic!("{:?}", back.roots[1]) };
    assert_eq!(*modifier, sdfmarch::scene::Modifier::Onion { thickness: 0.25 }, "the file keeps the modifier");
    assert_eq!(back.roots[1].transform, h.state().doc.roots[1].transform);
    assert!(matches!(child.kind, ItemKind::Primitive { shape: Primitive::Sphere { radius: 1.0 }, .. }));
}

/// Deleting a modifier's child deletes the modifier, which modifies nothing without it.
#[test]
fn deleting_a_modifier_s_child_takes_the_modifier_with_it() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.state_mut().modify_with(&[1], sdfmarch::scene::ModifierKind::Round);
    assert!(matches!(h.state().doc.roots[1].kind, ItemKind::Modifier { .. }));
    h.state_mut().delete(&[1, 0]);
    h.run();
    let v = h.state();
    assert_eq!(v.doc.roots.len(), 1, "{:?}", v.doc.roots);
    assert!(matches!(v.doc.roots[0].kind, ItemKind::Primitive { .. }));
}

/// A click on a modified sphere selects the modifier, whose shape is the one seen: the
/// outline and the gizmo then act on it.
#[test]
fn a_click_on_a_modified_node_selects_the_modifier() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.state_mut().modify_with(&[1], sdfmarch::scene::ModifierKind::Round);
    h.state_mut().modify_with(&[1], sdfmarch::scene::ModifierKind::Onion);
    h.state_mut().select(None);
    h.run();
    let rect = h.state().viewport_rect;
    click(&h, sphere_centre(rect, 1.5));
    h.run();
    assert_eq!(h.state().selected, Some(vec![1]), "the outer modifier, not the sphere at [1, 0, 0]");
}

/// The right sphere of [`two_spheres`] (unit, at x = 1.5) repeated from the item's menu:
/// 3 by 3 copies, 2.5 apart (2.5 times the sphere's reach, so that each fits its cell):
/// the compiled field is inside a copy at each copy's centre. The inspector drags a
/// count in whole steps (5 copies along x: the centre of the copy 5 beyond the middle
/// one's is inside), and a mirror's axes are checkboxes (a mirror put over the repeat,
/// the grid symmetric about its frame, draws the same copies).
#[test]
fn a_repeat_from_the_item_menu_copies_the_node() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.get_by_label("sphere #1").click_secondary();
    h.run();
    click_through(&mut h, &["Modify with", "repeat"]);
    let field = |h: &Harness<'_, Viewer>, x: f64, z: f64| -> f64 {
        sdfmarch::cpu::distance(&h.state().compiled.tape, glam::DVec3::new(x, 0.0, z))
    };
    for (x, z) in [(-1.0, -2.5), (1.5, 0.0), (4.0, 2.5)] {
        assert!((field(&h, x, z) + 1.0).abs() < 1e-6, "inside the copy at ({x}, {z}): {}", field(&h, x, z));
    }
    assert!(field(&h, 6.5, 0.0) > 0.0, "no copy past the third");
    let counts = h.get_all_by_role_and_label(Role::SpinButton, "counts").next().expect("the counts' drags");
    counts.set_value_accesskit(5.0);
    h.run();
    let ItemKind::Modifier { modifier, .. } = &h.state().doc.roots[1].kind else { panic!("still a modifier") };
    assert_eq!(*modifier, sdfmarch::scene::Modifier::Repeat { spacing: Vec3::splat(2.5), counts: [5, 1, 3] });
    assert!((field(&h, 6.5, 0.0) + 1.0).abs() < 1e-6, "a fifth copy along x: {}", field(&h, 6.5, 0.0));
    h.state_mut().modify_with(&[1], sdfmarch::scene::ModifierKind::Mirror);
    h.run();
    h.get_all_by_role_and_label(Role::CheckBox, "axes").nth(2).expect("the z axis's checkbox").click();
    h.run();
    let ItemKind::Modifier { modifier, .. } = &h.state().doc.roots[1].kind else { panic!("a mirror") };
    assert_eq!(*modifier, sdfmarch::scene::Modifier::Mirror { axes: [true, false, true] });
    assert!((field(&h, 4.0, 2.5) + 1.0).abs() < 1e-6, "the mirrored grid's copy at (4, 2.5)");
}

/// The left sphere of [`two_spheres`] (unit, at x = -1.5) as a polar repeat from the
/// item's menu: the sphere moves out along x by twice its reach, so that its six copies
/// lie on a circle of radius 2 about where it was, the compiled field inside each at its
/// centre, and none where the sphere was.
#[test]
fn a_polar_repeat_from_the_item_menu_rings_the_node() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.state_mut().modify_with(&[0], sdfmarch::scene::ModifierKind::Polar);
    h.run();
    let tape = &h.state().compiled.tape;
    for k in 0..6 {
        let a = std::f64::consts::TAU * k as f64 / 6.0;
        let centre = glam::DVec3::new(-1.5 + 2.0 * a.cos(), 0.0, 2.0 * a.sin());
        let d: f64 = sdfmarch::cpu::distance(tape, centre);
        assert!((d + 1.0).abs() < 1e-6, "inside copy {k} at {centre}: {d}");
    }
    let d: f64 = sdfmarch::cpu::distance(tape, glam::DVec3::new(-1.5, 0.0, 0.0));
    assert!((d - 1.0).abs() < 1e-6, "the ring's centre lies 1 from each copy: {d}");
}

/// The right sphere of [`two_spheres`] twisted from the item's menu: the rate is the
/// example's over the sphere's reach (1.5 for the unit sphere), and the inspector's drag
/// of it sets it. The twist takes the sphere's place, so the sphere lies about its axis
/// and turns into itself: the compiled field 2 from its centre is 1.
#[test]
fn a_twist_from_the_item_menu_warps_the_node() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.state_mut().modify_with(&[1], sdfmarch::scene::ModifierKind::Twist);
    h.run();
    let ItemKind::Modifier { modifier, .. } = &h.state().doc.roots[1].kind else { panic!("a twist") };
    assert_eq!(*modifier, sdfmarch::scene::Modifier::Twist { rate: 1.5 });
    let rate = h.get_all_by_role_and_label(Role::SpinButton, "rate").next().expect("the rate's drag");
    rate.set_value_accesskit(3.0);
    h.run();
    let ItemKind::Modifier { modifier, .. } = &h.state().doc.roots[1].kind else { panic!("still a twist") };
    assert_eq!(*modifier, sdfmarch::scene::Modifier::Twist { rate: 3.0 });
    let d: f64 = sdfmarch::cpu::distance(&h.state().compiled.tape, glam::DVec3::new(1.5, 0.0, 2.0));
    assert!((d - 1.0).abs() < 1e-6, "the sphere about the twist's axis: {d}");
}
