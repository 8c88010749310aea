//! Observations and actions.
//!
//! The action is LIBERO's 7-D vector in [-1, 1]: `[dx, dy, dz, rx, ry, rz, gripper]`;
//! position deltas scale to ±5 cm per control step, rotation deltas (axis-angle) to
//! ±0.5 rad per step, gripper -1 opens and +1 closes.

use serde::{Deserialize, Serialize};

pub const ACTION_DIM: usize = 7;
pub type Action = [f32; ACTION_DIM];
/// Number of arm joints.
pub const ARM_DOF: usize = 7;

/// Proprioception.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Proprio {
    /// End-effector (tool centre point) position, world frame, metres.
    pub ee_pos: [f32; 3],
    /// End-effector orientation, unit quaternion `[x, y, z, w]`.
    pub ee_quat: [f32; 4],
    /// Distance between the fingers, metres.
    pub gripper: f32,
    pub joints: [f32; ARM_DOF],
}

/// Object-centric state of one scene entity.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ObjectObs {
    pub name: String,
    pub category: String,
    pub fixture: bool,
    /// World position and orientation (`[x, y, z, w]`).
    pub pos: [f32; 3],
    pub quat: [f32; 4],
    /// Position relative to the end effector, expressed in the end-effector frame.
    pub rel_pos: [f32; 3],
    /// Orientation relative to the end effector.
    pub rel_quat: [f32; 4],
    /// Joint positions of the entity's articulations (drawers, door, knob), in the order
    /// of its category's joints; empty for rigid objects.
    pub joints: Vec<f32>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Control step index since reset.
    pub step: u32,
    pub proprio: Proprio,
    /// One entry per scene entity, in the scene's declaration order (fixtures first).
    pub objects: Vec<ObjectObs>,
}

impl Observation {
    pub fn object(&self, name: &str) -> Option<&ObjectObs> {
        self.objects.iter().find(|o| o.name == name)
    }
}
