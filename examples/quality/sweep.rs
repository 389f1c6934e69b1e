//! The sweep's design: the settings it renders, in series drawn together.

use sdfmarch::gpu::KernelKind;
use sdfmarch::scene::RenderSettings;

use crate::{EPSILON_SCALES, OMEGAS, STEPS};

/// One point of the sweep. `kernel` is `None` on the CPU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    pub kernel: Option<KernelKind>,
    pub max_steps: u32,
    pub epsilon_scale: f32,
    pub omega: f32,
}

/// A kernel's name in the outputs: `cpu` for the CPU tracer.
pub fn kernel_name(kernel: Option<KernelKind>) -> String {
    kernel.map_or_else(|| "cpu".to_string(), |k| k.name().to_string())
}

impl Setting {
    pub fn kernel_name(&self) -> String {
        kernel_name(self.kernel)
    }

    pub fn apply(&self, base: &RenderSettings) -> RenderSettings {
        let default = RenderSettings::default();
        RenderSettings {
            max_steps: self.max_steps,
            epsilon: default.epsilon * self.epsilon_scale,
            omega: self.omega,
            ..*base
        }
    }
}

/// A group of settings drawn as one series.
pub struct Sweep {
    /// Short name, for the CSV.
    pub id: String,
    /// Legend text.
    pub label: String,
    pub settings: Vec<Setting>,
}

/// The sweep design: see the top of this file.
pub fn design(kernels: &[Option<KernelKind>]) -> Vec<Sweep> {
    let default = RenderSettings::default();
    let mut steps = STEPS.to_vec();
    if !steps.contains(&default.max_steps) {
        steps.push(default.max_steps);
        steps.sort_unstable();
    }
    let first = kernels[0];
    let at = |kernel, epsilon_scale, omega| {
        steps.iter().map(move |&max_steps| Setting { kernel, max_steps, epsilon_scale, omega })
    };
    let mut sweeps = vec![Sweep {
        id: "grid".into(),
        label: format!("steps x epsilon scale, omega {}, {}", default.omega, kernel_name(first)),
        settings: EPSILON_SCALES.iter().flat_map(|&e| at(first, e, default.omega)).collect(),
    }];
    for &omega in OMEGAS.iter().filter(|&&o| o != default.omega) {
        sweeps.push(Sweep {
            id: format!("omega-{omega}"),
            label: format!("steps, omega {omega}"),
            settings: at(first, 1.0, omega).collect(),
        });
    }
    for &kernel in &kernels[1..] {
        sweeps.push(Sweep {
            id: format!("kernel-{}", kernel_name(kernel)),
            label: format!("steps, {} kernel", kernel_name(kernel)),
            settings: at(kernel, 1.0, default.omega).collect(),
        });
    }
    sweeps
}
