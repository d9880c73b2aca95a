//! One table's mechanical parameters: platform, payload, layout.

use nalgebra::Vector3;

use super::body::RigidMass;
use crate::hydraulics::ParamError;
use crate::kinematics::LayoutParams;
use crate::validate::param::positive;

/// Mechanical parameters of one table.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TableParams {
    /// The platform: 5 t (paper eq 1, m_0), 2.5 m x 2.5 m (Table 1) x 0.6 m deep box girder
    /// (our estimate), centre of mass 0.15 m above the horizontal hinge plane (our estimate:
    /// horizontal actuators attach below mid-depth, which makes translations rock the table).
    pub platform: RigidMass,
    /// Rigid payload fixed to this table only (fixtures, a specimen part not modelled as a
    /// body), relative to the DOF origin. Default none (the shared specimen is a separate body).
    pub payload: RigidMass,
    /// Height of the table top (specimen attachment plane) above the DOF origin, m. Default 0.3.
    pub top_height: f64,
    /// Hinge layout (Table 1: D1/D2/D3 = 2.547/1.55/2.7 m).
    pub layout: LayoutParams,
}

impl Default for TableParams {
    fn default() -> Self {
        Self {
            platform: RigidMass::box_shape(5000.0, Vector3::new(2.5, 2.5, 0.6), Vector3::new(0.0, 0.0, 0.15)),
            payload: RigidMass::default(),
            top_height: 0.3,
            layout: LayoutParams::default(),
        }
    }
}

impl TableParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.platform.validate().map_err(|e| e.within("platform"))?;
        positive("platform.mass", self.platform.mass)?;
        self.payload.validate().map_err(|e| e.within("payload"))?;
        positive("layout.d1", self.layout.d1)?;
        positive("layout.d2", self.layout.d2)?;
        positive("layout.d3", self.layout.d3)?;
        positive("layout.half_width", self.layout.half_width)
    }

    /// Platform and payload as one rigid mass about the DOF origin.
    pub fn body(&self) -> RigidMass {
        self.platform.combine(&self.payload)
    }
}
