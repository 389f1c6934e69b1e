//! The reference sphere tracer's march: plain and over-relaxed steps over the lattice,
//! and the contact settled, as [`march`](crate::docs::march) defines them.
//! `shaders/march.wgsl` is the WGSL twin, step for step.

use super::objects::RayState;
use super::pixel::{Pixel, Tracer};
use crate::march::{Lattice, Refine, Settled, relaxation};
use crate::real::{Real, V3};

impl<T: Real> Tracer<'_, T> {
    /// Sphere-traces from `t0` to `t1` on the ray's `lattice` and returns the depth of
    /// the hit, if any, over the objects of `list` where there is one (a tile's). The algorithm is the one the
    /// [`march`](crate::docs::march) module describes; `lip = 1 + cone` bounds how fast `g`,
    /// `d` less the tolerance, changes along the ray. A march that runs out of steps
    /// extrapolates its contact (`march`, "The ends").
    #[allow(clippy::too_many_arguments)]
    pub fn march(
        &self,
        o: V3<T>,
        dir: V3<T>,
        t0: T,
        t1: T,
        lattice: &Lattice<T>,
        list: Option<&[u32]>,
        stack: &mut Vec<T>,
        hint: &mut usize,
        out: &mut Pixel<T>,
    ) -> Option<T> {
        let mut omega = self.omega;
        let lip = T::ONE + lattice.cone;
        let mut t = t0;
        let (mut t_prev, mut d_prev) = (t0, T::ZERO);
        let mut refine: Option<Refine<T>> = None;
        // Whether the step to this point went past the plain one; whether the step from it
        // must be plain.
        let (mut relaxed, mut plain) = (false, false);
        let mut ray = RayState { dir, cone: lattice.cone, leaf: None };
        // The point kept before `t_prev`, with its `g`, and how many points were kept.
        let (mut before, mut kept) = ((t0, T::ZERO), 0u32);
        while out.steps < self.setup.settings.max_steps {
            let tol = lattice.tolerance(t);
            // A bound above the tolerance decides this step as the exact value would;
            // settling a contact needs the exact value.
            let floor = if refine.is_some() { T::INFINITY } else { tol };
            let (d, evals, reach) = self.primary(o + dir * t, &mut ray, stack, hint, list, floor);
            out.steps += 1;
            out.node_evals += evals;
            if self.count_floor {
                out.floor += self.floor_at(o + dir * t);
            }
            let tiny = T::of(1e-6) * t;
            if let Some(r) = refine.as_mut() {
                match r.step(t, d, tiny) {
                    Settled::Hit(depth) => return Some(depth),
                    Settled::Next => t = r.next(t1),
                }
                continue;
            }
            if d == T::ZERO && out.steps == 1 {
                // The ray starts on a surface, where d and the tolerance are both 0: step
                // off it, without over-relaxation (whose fallback would step back), and
                // see which side the ray is on.
                omega = T::ONE;
                t = t + T::of(1e-6) * (T::ONE + t);
                continue;
            }
            let g = d - tol;
            let g_prev = d_prev - lattice.tolerance(t_prev);
            if relaxed && (g < T::ZERO || g + g_prev < lip * (t - t_prev)) {
                t = lattice.plain_step(t_prev, g_prev);
                (relaxed, plain) = (false, true);
                continue;
            }
            if g < T::ZERO {
                // Starting inside a solid, or already on the surface: the hit is here.
                if d <= T::ZERO && (d_prev <= T::ZERO || t <= t_prev) {
                    return Some(t);
                }
                // On the surface already, or asked for the contact alone.
                if (d >= T::ZERO && d <= tiny) || !self.setup.settings.refine {
                    return Some(t);
                }
                let r = Refine::new((t_prev, d_prev), (t, d));
                t = r.next(t1);
                refine = Some(r);
                continue;
            }
            // None is left where the cone clears `t1`, or no lattice point is. A cell bound's
            // step reaches past the point's cone, to where its ball ends.
            let plain_step = lattice.plain_step(t, g.max(reach - tol));
            if plain_step >= t1 {
                return None;
            }
            // The first step, and the one after a fallback, are plain.
            let w = if plain || t <= t_prev { T::ONE } else { relaxation(omega, (d_prev - d) / (t - t_prev)) };
            let target = if w > T::ONE { plain_step.max((t + w * g / lip).min(t1)) } else { plain_step };
            (relaxed, plain) = (target > plain_step, false);
            (before, kept) = ((t_prev, g_prev), kept + 1);
            (t_prev, d_prev) = (t, d);
            t = target;
        }
        // Out of steps while settling: still a hit.
        if let Some(r) = refine {
            return Some(r.depth());
        }
        // Else a hit where the line through the last two points' `g` crosses 0 within the
        // span, at the depth where the line through their `d` does, where `d` falls too
        // (else it crosses behind them), else where `g`'s does.
        let (ta, ga) = before;
        let (tb, gb) = (t_prev, d_prev - lattice.tolerance(t_prev));
        let contact = tb + gb * (tb - ta) / (ga - gb);
        if kept < 2 || ga <= gb || contact > t1 {
            return None;
        }
        let da = ga + lattice.tolerance(ta);
        Some(if da > d_prev { (tb + d_prev * (tb - ta) / (da - d_prev)).min(t1) } else { contact })
    }
}
