// `surface` for shaded renders: the normal, material and shaded colour.

fn surface(ray: Ray, t: f32) -> Surface {
    return shade_surface(ray, t);
}
