//! The explicit "no closure" member of the family: `nu_t = 0` everywhere.

use super::{ClosureInfo, FlowContext, TurbulenceClosure};
use crate::error::MpsError;
use crate::math::Real;

/// No turbulence model.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoClosure;

impl TurbulenceClosure for NoClosure {
    fn name(&self) -> &'static str {
        "none"
    }
    fn eddy_viscosity(
        &mut self,
        _ctx: &FlowContext,
        nu_t: &mut [Real],
    ) -> Result<ClosureInfo, MpsError> {
        nu_t.fill(0.0);
        Ok(ClosureInfo::default())
    }
}
