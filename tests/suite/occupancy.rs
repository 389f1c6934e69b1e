//! Every configuration that `cargo bench --bench occupancy` compares draws the baseline's
//! picture, so that the benchmark compares equal work: each variant once at 64x64 on a
//! shaded smooth chain, against the baseline, which is itself held to the f32 CPU path.
//! The fragment pass is held to the rounding bounds, not bit for bit: a driver may
//! compile the same code differently for another stage (lavapipe does not).
//! Also the fragment pass's refusal of targets it cannot draw into.

#[path = "../../benches/occupancy/variants.rs"]
#[allow(dead_code)]
mod variants;

use crate::common;

use common::agree::{ROUNDING, assert_agree, assert_cull_agrees};
use sdfmarch::gpu::{COLOR_FORMAT, Pass, RenderTargets};
use sdfmarch::{Error, GpuError};
use variants::{Case, Variant, apply};

const SIZE: [u32; 2] = [64, 64];

#[test]
fn every_variant_draws_the_baseline_picture() {
    let Some(mut r) = common::gpu::shared() else { return };
    let case = Case::right_chain(6);
    let settings =
        apply(&mut r, &case, Variant::Baseline, SIZE).unwrap().expect("the baseline always applies").settings;
    let baseline = r.render(&case.camera, &case.lighting, &settings).unwrap();
    let tape = sdfmarch::compile::Tape::compile(&case.scene).unwrap();
    let cpu = sdfmarch::cpu::render::<f32>(&tape, &case.camera, &case.lighting, &settings).unwrap();
    assert_agree("baseline against the CPU", &baseline, &cpu, ROUNDING);
    assert!(baseline.stats.hits > 500, "the chain fills part of the view: {} hits", baseline.stats.hits);
    for variant in Variant::all().into_iter().skip(1) {
        let what = format!("{variant:?}");
        let settings =
            apply(&mut r, &case, variant, SIZE).unwrap().unwrap_or_else(|| panic!("{what} applies")).settings;
        let mut frame = r.render(&case.camera, &case.lighting, &settings).unwrap();
        if variant == Variant::Materials {
            // Its second material is a copy of the first under another id: the ids
            // differ by construction, the normals and the picture do not.
            frame.material_ids = None;
        }
        match variant {
            // The same kernel, scheduled otherwise: the same picture and counters, bit for bit.
            Variant::Workgroup(_) => {
                assert_eq!(frame.depth, baseline.depth, "{what}: depth");
                assert_eq!(frame.counts, baseline.counts, "{what}: counters");
                assert_eq!(frame.color, baseline.color, "{what}: colour");
            }
            Variant::Without(_) | Variant::NoCulling => assert_cull_agrees(&what, &baseline, &frame),
            // No shading: the same depths as the shaded frame on every pixel, bit for bit.
            Variant::DepthOnly => {
                let differ =
                    frame.depth.iter().zip(&baseline.depth).filter(|(a, b)| a.to_bits() != b.to_bits()).count();
                assert_eq!(differ, 0, "{what}: {differ} depths differ from the shaded frame's");
            }
            _ => {
                assert_agree(&what, &frame, &baseline, ROUNDING);
            }
        }
    }
}

/// The fragment pass draws into all three targets at one size: it refuses the
/// placeholders of `RenderTargets::color_only` and a colour texture that is no render
/// attachment, with an error that says so.
#[test]
fn the_fragment_pass_refuses_targets_it_cannot_draw_into() {
    let Some(mut r) = common::gpu::shared() else { return };
    let case = Case::one_sphere();
    let settings = apply(&mut r, &case, Variant::Fragment, SIZE).unwrap().unwrap().settings;
    let texture = |usage| {
        r.device().create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: SIZE[0], height: SIZE[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: COLOR_FORMAT,
            usage,
            view_formats: &[],
        })
    };
    let storage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC;
    let cases = [
        (
            RenderTargets::color_only(r.device(), texture(storage | wgpu::TextureUsages::RENDER_ATTACHMENT)),
            "with_color",
        ),
        (RenderTargets::with_color(r.device(), texture(storage)), "RENDER_ATTACHMENT"),
    ];
    for (targets, says) in cases {
        let mut encoder = r.device().create_command_encoder(&Default::default());
        match r.encode(&mut encoder, &targets.unwrap(), &case.camera, &case.lighting, &settings) {
            Err(Error::Gpu(GpuError::Target(message))) => assert!(message.to_string().contains(says), "{message}"),
            other => panic!("expected a target error naming {says}, got {other:?}"),
        }
    }
    r.set_pass(Pass::Compute);
}
