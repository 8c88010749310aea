//! Grasp planning from collision boxes: across, knob, rim, handle.

/// Widest thing the fingers close across comfortably (m).
pub const MAX_WIDTH: f64 = 0.068;
/// Minimum TCP height above the support so the finger tips clear it (m).
pub const TIP_CLEARANCE: f64 = 0.0125;

// ---- across ------------------------------------------------------------------------------

/// Objects lower than this are grasped at mid-height (m) ...
pub const FLAT_HEIGHT: f64 = 0.05;
/// ... taller ones this far below their top (m) ...
pub const BELOW_TOP: f64 = 0.025;
/// ... or this fraction of their height, if less ...
pub const BELOW_TOP_FRACTION: f64 = 0.3;
/// ... and always at least this far below the top (m).
pub const MIN_BELOW_TOP: f64 = 0.004;
/// The cross-section is that of the boxes within this of the grasp height (m).
pub const BAND: f64 = 0.015;
/// What the open fingers sweep fits their travel with this to spare (m).
pub const SWEEP_SPARE: f64 = 0.004;
/// Across axes are scored by width plus this much per radian of wrist turn (m/rad).
pub const ACROSS_TURN_WEIGHT: f64 = 0.01;
/// The fingers open this much wider than the object on each side (m).
pub const OPEN_MARGIN: f64 = 0.012;

// ---- knob ----------------------------------------------------------------------------------

/// A knob's boxes reach within this of the object's top (m).
pub const KNOB_BAND: f64 = 0.012;
/// A knob stands within this fraction of the object's larger horizontal extent from its
/// origin ...
pub const KNOB_REACH: f64 = 0.3;
/// ... or this distance, if more (m): the raised end of a pan's handle, far out, is no knob
/// (held there the object tips out of the fingers; git c0dcfc0).
pub const KNOB_MIN_REACH: f64 = 0.02;
/// A knob is at most this wide across the closing axis ...
pub const KNOB_MAX_WIDTH: f64 = 0.04;
/// ... and this long along it (m).
pub const KNOB_MAX_LENGTH: f64 = 0.05;
/// The knob is pinched this far below its top (m).
pub const KNOB_BELOW_TOP: f64 = 0.008;
/// Each finger this far open for a knob (m).
pub const KNOB_OPEN: f64 = 0.025;

// ---- rim and handle ------------------------------------------------------------------------

/// The wall ring: the boxes reaching within this of the object's top (m).
pub const RING_BAND: f64 = 0.02;
/// Boxes farther than this outside the ring's radius are a handle; the wall is within it
/// (m).
pub const RING_WALL: f64 = 0.012;
/// The rim is pinched this far below the wall's top (m).
pub const RIM_BELOW_TOP: f64 = 0.012;
/// Rim grasps are tried in this many directions around the ring.
pub const RIM_DIRECTIONS: u32 = 12;
/// A direction needs a wall box within this of the ring there (m).
pub const RIM_WALL_NEAR: f64 = 0.015;
/// Each finger this far open for a rim (m).
pub const RIM_OPEN: f64 = 0.022;
/// The hand clears other objects by this much at a rim grasp (m).
pub const RIM_FLOOR_MARGIN: f64 = 0.004;
/// Rim grasps are scored by the distance to the hand plus this much per radian of wrist
/// turn (m/rad).
pub const RIM_TURN_WEIGHT: f64 = 0.02;
/// The width expected between the fingers closed on a rim (m).
pub const RIM_WIDTH: f64 = 0.006;
/// A handle's bar: of its box's axes, the closing axis is among those with a vertical
/// component below this.
pub const BAR_MAX_TILT: f64 = 0.3;
/// The bar must be taller than the fingers by this much (m) ...
pub const BAR_SPARE: f64 = 0.006;
/// ... and reach no lower than this below the object's bottom (m).
pub const BAR_BELOW_BOTTOM: f64 = 0.01;
/// The fingers' top this far under the bar's top (m) ...
pub const BAR_TOP_GAP: f64 = 0.003;
/// ... and the bar this far behind the finger tips' line (m).
pub const BAR_DEPTH: f64 = 0.004;
