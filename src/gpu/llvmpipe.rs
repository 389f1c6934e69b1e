//! The one workaround for a driver: llvmpipe, Mesa's software rasteriser (lavapipe, which
//! CI uses), ends every loop of an invocation once their iterations together reach
//! [`LOOP_LIMIT`], and from then on computes silently wrong distances. The renderer
//! unrolls the interpreter where a pixel could get there, and refuses a frame that even
//! the most unrolled interpreter could not finish.

use crate::scene::{Lighting, RenderSettings};
use crate::{GpuError, Result};

/// llvmpipe ends all loops of an invocation once their iterations add up to this.
pub(super) const LOOP_LIMIT: u64 = 65535;

/// The loop iterations of one evaluation at most: of a primary ray's (over its tile's
/// objects, where it has a tile list), and of any other (over every object).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct LoopIterations {
    pub primary: u64,
    pub full: u64,
}

/// The most instructions per interpreter iteration.
const MAX_UNROLL: u64 = 16;

/// The instructions per interpreter iteration ([`KernelKey::unroll`](super::KernelKey::unroll)) that keep
/// a pixel's worst case under llvmpipe's loop limit on a CPU adapter: 1 where it is under
/// anyway, 4 under four times the limit, 16 under sixteen times, and past that
/// [`GpuError::LoopLimit`]. The worst case is the primary steps times
/// `iterations.primary`, plus, where the frame is shaded, four normal taps, the material
/// sample, the ambient occlusion's samples and every shadow step of every shadowed light
/// times `iterations.full`.
/// Adapters that are not CPUs always get 1.
pub(super) fn unroll(
    cpu_adapter: bool,
    settings: &RenderSettings,
    lighting: &Lighting,
    iterations: LoopIterations,
) -> Result<u32> {
    let shadow_rays = lighting.lights.iter().filter(|l| l.shadows).count() as u64;
    let surface = match settings.shading {
        true => 5 + settings.ao_samples as u64 + settings.shadow_steps as u64 * shadow_rays,
        false => 0,
    };
    let worst = (settings.max_steps as u64)
        .saturating_mul(iterations.primary)
        .saturating_add(surface.saturating_mul(iterations.full));
    Ok(match worst {
        _ if !cpu_adapter || worst < LOOP_LIMIT => 1,
        _ if worst < 4 * LOOP_LIMIT => 4,
        _ if worst < MAX_UNROLL * LOOP_LIMIT => MAX_UNROLL as u32,
        _ => return Err(GpuError::LoopLimit { worst, limit: MAX_UNROLL * LOOP_LIMIT }.into()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same bound for every evaluation.
    fn same(n: u64) -> LoopIterations {
        LoopIterations { primary: n, full: n }
    }

    /// Settings with `max_steps` primary steps and no shadows: a pixel's worst case is
    /// `max_steps + 5` evaluations.
    fn steps(max_steps: u32) -> (RenderSettings, Lighting) {
        (RenderSettings { max_steps, shadow_steps: 0, ..RenderSettings::default() }, Lighting::default())
    }

    #[test]
    fn unrolls_only_past_the_limit_on_cpu_adapters() {
        let (s, l) = steps(251);
        // 256 evaluations of 256 iterations: 65536, one past the limit.
        let unroll = |cpu, s: &RenderSettings, n| unroll(cpu, s, &l, n).unwrap();
        assert_eq!(unroll(true, &s, same(255)), 1, "65280 iterations are within the limit");
        assert_eq!(unroll(true, &s, same(256)), 4);
        assert_eq!(unroll(false, &s, same(256)), 1, "a hardware GPU never unrolls");
        // 257 evaluations of 255 iterations reach the limit exactly: loops end there.
        let (s257, _) = steps(252);
        assert_eq!(unroll(true, &s257, same(255)), 4);
        assert_eq!(unroll(true, &s, same(4 * 255)), 4, "261120 iterations are within four times the limit");
        assert_eq!(unroll(true, &s, same(4 * 256)), 16);
        assert_eq!(unroll(true, &s, same(16 * 255)), 16, "1044480 iterations are within sixteen times the limit");
        assert_eq!(unroll(false, &s, same(1 << 20)), 1);
    }

    /// Past what sixteen instructions per iteration cover, the frame is refused, saying
    /// how far it is past; a hardware GPU has no such limit.
    #[test]
    fn refuses_what_unrolling_cannot_cover() {
        let (s, l) = steps(251);
        match unroll(true, &s, &l, same(16 * 256)) {
            Err(crate::Error::Gpu(GpuError::LoopLimit { worst, limit })) => {
                assert_eq!((worst, limit), (256 * 16 * 256, 16 * LOOP_LIMIT));
            }
            other => panic!("expected a loop-limit error, got {other:?}"),
        }
        assert_eq!(unroll(false, &s, &l, same(u64::MAX)).unwrap(), 1);
    }

    /// A primary ray over a short tile list, in a depth-only frame, stays under the limit
    /// however long the whole tape is: unrolling follows the work.
    #[test]
    fn follows_the_primary_rays_lists_without_shading() {
        let (s, l) = steps(251);
        let depth_only = RenderSettings { shading: false, ..s };
        let lists = LoopIterations { primary: 16, full: 1 << 20 };
        assert_eq!(unroll(true, &depth_only, &l, lists).unwrap(), 1);
        let shaded = LoopIterations { full: 1 << 17, ..lists };
        assert_eq!(unroll(true, &s, &l, shaded).unwrap(), 16, "shading evaluates over every object");
    }

    #[test]
    fn counts_every_shadow_step_of_every_shadowed_light() {
        let (mut s, mut l) = steps(100);
        s.shadow_steps = 50;
        let shadowed = l.lights[0];
        l.lights = vec![shadowed, shadowed, crate::scene::DirectionalLight { shadows: false, ..shadowed }];
        // 100 + 5 + 2 * 50 = 205 evaluations per pixel; 65535 / 205 = 319.7.
        assert_eq!(unroll(true, &s, &l, same(319)).unwrap(), 1);
        assert_eq!(unroll(true, &s, &l, same(320)).unwrap(), 4);
    }
}
