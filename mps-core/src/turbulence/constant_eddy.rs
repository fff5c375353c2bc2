//! Constant eddy viscosity (Fayyaz & Kolahdoozan; the paper's Fig. 12 uses 0.002 m^2/s).

use super::{ClosureInfo, FlowContext, TurbulenceClosure};
use crate::error::MpsError;
use crate::math::Real;
use crate::particles::ParticleKind;

/// `nu_t = const` on fluid particles, capped by the diffusion limit.
#[derive(Clone, Copy, Debug)]
pub struct ConstantEddy {
    /// Eddy viscosity (m^2/s).
    pub nu_t: Real,
}

impl TurbulenceClosure for ConstantEddy {
    fn name(&self) -> &'static str {
        "constant"
    }
    fn eddy_viscosity(
        &mut self,
        ctx: &FlowContext,
        nu_t: &mut [Real],
    ) -> Result<ClosureInfo, MpsError> {
        let v = self.nu_t.min(ctx.nu_t_max);
        let mut capped = 0;
        for (i, out) in nu_t.iter_mut().enumerate() {
            *out = if ctx.kind[i] == ParticleKind::Fluid {
                if self.nu_t > ctx.nu_t_max {
                    capped += 1;
                }
                v
            } else {
                0.0
            };
        }
        Ok(ClosureInfo {
            max_nu_t: v,
            capped,
        })
    }
}
