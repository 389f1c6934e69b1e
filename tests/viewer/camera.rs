//! The camera and the pointer: framing, the views from the sides, orbiting by angle and
//! picking.

use super::*;

/// Framing fits a sphere into the narrower field of view: a portrait viewport frames by
/// its width, a landscape one by its height, 5% farther than touching (the sphere's
/// angular radius from the eye against the half fields of view, in closed form).
#[test]
fn framing_fits_the_narrower_field_of_view() {
    let bounds = sdfmarch::scene::Bounds { center: glam::DVec3::new(1.0, 2.0, 3.0), radius: 2.0, stretch: 1.0 };
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, 45.0);
    for aspect in [0.4f32, 1.0, 2.5] {
        let mut orbit = orbit::Orbit::from_camera(&camera);
        orbit.frame(&[bounds], aspect);
        let c = orbit.camera();
        let seen = (bounds.radius / (c.eye.as_dvec3() - bounds.center).length()).asin();
        let vertical = (45.0f64 / 2.0).to_radians();
        let narrower = vertical.min((vertical.tan() * aspect as f64).atan());
        assert!(seen < narrower && seen > 0.9 * narrower, "aspect {aspect}: {seen} rad against {narrower}");
        assert!((c.target.as_dvec3() - bounds.center).length() < 1e-6, "aspect {aspect}: aimed at {}", c.target);
    }
}

/// A row of three unit spheres 4 apart, framed in a view twice as wide as high, fills its
/// width: the outer spheres' far sides lie inside the half field of view across, and
/// within 8% of it, where their one bounding sphere (radius 5) would leave the row a
/// fifth of the view's width short on each side.
#[test]
fn framing_a_row_fills_the_view_s_width() {
    let row: Vec<_> = [-4.0, 0.0, 4.0]
        .map(|x| sdfmarch::scene::Bounds { center: glam::DVec3::new(x, 0.0, 0.0), radius: 1.0, stretch: 1.0 })
        .to_vec();
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, 45.0);
    let mut orbit = orbit::Orbit::from_camera(&camera);
    orbit.frame(&row, 2.0);
    let eye = orbit.camera().eye.as_dvec3();
    let across = ((45.0f64 / 2.0).to_radians().tan() * 2.0).atan();
    let d = eye.z;
    assert!(eye.x.abs() < 1e-6 && eye.y.abs() < 1e-6, "aimed at the row's middle from {eye}");
    let reach = (4.0 / d).atan() + (1.0 / (16.0 + d * d).sqrt()).asin();
    assert!(reach < across && reach > 0.92 * across, "{reach} rad against {across}");
}

#[test]
fn a_click_selects_the_primitive_the_projection_puts_there() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    let rect = h.state().viewport_rect;
    click(&h, sphere_centre(rect, 1.5));
    h.run();
    assert_eq!(h.state().selected, Some(vec![1]), "the right sphere, root 1");
    assert!(h.state().picked.as_deref().is_some_and(|p| p.starts_with("sphere #1")));
    // Midway between them, at x = 0: nothing, 0.5 units from either.
    click(&h, rect.center());
    h.run();
    assert_eq!(h.state().selected, None);
}

/// The keys 1, 3 and 7 look at the target from the front (+z), the right (+x) and above
/// (as steep as the orbit goes), keeping the distance, and 5 toggles the orthographic
/// projection; the eye's direction from the target is the axis' in closed form.
#[test]
fn the_number_keys_look_from_the_front_the_right_and_above() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    let distance = h.state().orbit.distance;
    let top = Vec3::new(0.0, orbit::MAX_PITCH.sin(), orbit::MAX_PITCH.cos());
    for (key, axis) in [(egui::Key::Num1, Vec3::Z), (egui::Key::Num3, Vec3::X), (egui::Key::Num7, top)] {
        h.key_press(key);
        h.run();
        let o = h.state().orbit;
        let seen = (o.camera().eye - o.target).normalize();
        assert!((seen - axis).length() < 1e-5 && (o.distance - distance).abs() < 1e-6, "{key:?}: from {seen}");
    }
    let ortho = h.state().orbit.orthographic;
    h.key_press(egui::Key::Num5);
    h.run();
    assert_eq!(h.state().orbit.orthographic, !ortho);
}

/// A drag across the whole viewport's width turns the view half a turn, whatever its
/// size, and a drag up its height tilts it by the same rate.
#[test]
fn orbiting_turns_by_angle_per_panel_width() {
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, 45.0);
    for width in [300.0, 1200.0] {
        let mut o = orbit::Orbit::from_camera(&camera);
        let (yaw, pitch) = (o.yaw, o.pitch);
        o.rotate(width, 0.0, width);
        assert!((o.yaw - (yaw - std::f32::consts::PI)).abs() < 1e-5, "width {width}: yaw {}", o.yaw);
        o.rotate(0.0, width * 0.25, width);
        assert!((o.pitch - (pitch + std::f32::consts::FRAC_PI_4)).abs() < 1e-5, "width {width}: pitch {}", o.pitch);
    }
}

/// Selecting the right sphere of two outlines it over the refined picture: the pixels
/// that the viewer counts as the selection's are those whose ray meets that sphere first
/// in closed form, but for a rim of grazing rays (under 1% of them), and none of the left
/// sphere's; the outline is drawn.
#[test]
fn the_selection_is_outlined_where_the_projection_puts_it() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.state_mut().select(Some(vec![1]));
    h.run();
    let v = h.state();
    assert!(v.selection_outline.is_some(), "the outline is drawn");
    let (size, camera) = (v.viewport.size, v.orbit.camera());
    let depth = v.viewport.depth().expect("the refined picture's depth");
    let mask = selection::mask(&v.selected_tape().expect("the selected sphere"), &camera, size, depth);
    let rays = camera.rays(size[0], size[1]);
    let meets = |o: glam::DVec3, d: glam::DVec3, x: f64| {
        let oc = o - glam::DVec3::new(x, 0.0, 0.0);
        let (b, c) = (oc.dot(d), oc.length_squared() - 1.0);
        (b * b - c >= 0.0).then(|| -b - (b * b - c).sqrt())
    };
    let (mut expected, mut differ) = (0, 0);
    for (k, &selected) in mask.iter().enumerate() {
        let (o, d) = rays.ray((k % size[0] as usize) as u32, (k / size[0] as usize) as u32);
        let right = meets(o, d, 1.5).is_some_and(|t| meets(o, d, -1.5).is_none_or(|l| t < l));
        assert!(!(selected && meets(o, d, -1.5).is_some()), "pixel {k}: the left sphere counted as selected");
        expected += right as usize;
        differ += (selected != right) as usize;
    }
    assert!(expected > 1000 && differ * 100 < expected, "{differ} of {expected} pixels differ");
}

/// The grid and axes, seen from above at 45°: about where the point (2.5, 0, 0) of the
/// x axis falls (the 3 x 3 pixels there) is red, about (0, 0, 2.5) of the z axis blue,
/// about (1, 0, 1.5) on the line x = 1 grey, and around (0.5, 0, 1.5), half a unit from
/// every line, clear; a surface in front of the plane hides the line there.
#[test]
fn the_grid_and_axes_lie_on_the_ground_behind_surfaces() {
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 6.0, 6.0), Vec3::ZERO, 50.0);
    let size = [320u32, 240];
    let rect = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(320.0, 240.0));
    let around = |p: Vec3| {
        let at = gizmo::project(&camera, rect, p).expect("in front");
        let (x, y) = (at.x as usize, at.y as usize);
        (y - 1..=y + 1).flat_map(move |j| (x - 1..=x + 1).map(move |i| j * 320 + i))
    };
    let mut depth = vec![f32::INFINITY; 320 * 240];
    let image = grid::image(&camera, size, &depth);
    let any =
        |image: &egui::ColorImage, p: Vec3, f: &dyn Fn(egui::Color32) -> bool| around(p).any(|k| f(image.pixels[k]));
    assert!(any(&image, Vec3::X * 2.5, &|c| c.r() > 2 * c.g() && c.r() > 2 * c.b()), "the x axis");
    assert!(any(&image, Vec3::Z * 2.5, &|c| c.b() > 2 * c.r() && c.b() > 2 * c.g()), "the z axis");
    let line = Vec3::new(1.0, 0.0, 1.5);
    assert!(any(&image, line, &|c| c.a() > 0 && c.r() == c.g() && c.g() == c.b()), "a grid line");
    assert!(!any(&image, Vec3::new(0.5, 0.0, 1.5), &|c| c != egui::Color32::TRANSPARENT), "between the lines");
    for k in around(line) {
        depth[k] = 3.0;
    }
    assert!(!any(&grid::image(&camera, size, &depth), line, &|c| c != egui::Color32::TRANSPARENT), "behind a surface");
}
