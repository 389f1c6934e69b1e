// `surface` for depth-only renders: the background, and no normal or material.

fn surface(ray: Ray, t: f32) -> Surface {
    return Surface(config.background, vec3f(0.0), 0xffffffffu);
}
