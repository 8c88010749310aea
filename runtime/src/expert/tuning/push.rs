//! `push_to`: the push height, the choice of direction, the approach, the push, the retreat.

/// The fingers push this high above the object's bottom (or the table, if lower) (m).
pub const PUSH_HEIGHT: f64 = 0.0125;
/// Push directions are tried turned from the straight line to the goal in steps of this
/// many degrees (0, +-20, ... +-80: nine; git 9b3ccc3).
pub const TURN_STEP_DEG: f64 = 20.0;
/// How many directions are tried.
pub const TURNS: u32 = 9;
/// The gripper's floor at a pusher spot is computed with this margin (m) ...
pub const SPOT_FLOOR_MARGIN: f64 = 0.003;
/// ... and the spot is taken when the gripper's floor there is more than this
/// above the push height (m).
pub const SPOT_TOL: f64 = 0.004;
/// The way ahead is checked this far along the direction (m) ...
pub const AHEAD: f64 = 0.05;
/// ... under a disc of this fraction of the object's smaller half extent ...
pub const AHEAD_RADIUS: f64 = 0.8;
/// ... and is blocked by a fixture, or an object no lighter than the pushed one (a
/// lighter one is shoved along; git e4a4392), reaching more than this above the object's
/// bottom (m).
pub const BLOCK_TOL: f64 = 0.004;
/// The mass of an object whose category gives none (kg).
pub const DEFAULT_MASS: f64 = 1.0;
/// The fingers' face this far behind the object's face before pressing (m).
pub const PUSHER_GAP: f64 = 0.004;

/// The way to the pusher spot is checked this wide on each side (m) ...
pub const PATH_PAD: f64 = 0.05;
/// ... and travelled with the finger tips this high over it (m) ...
pub const TRAVEL_CLEARANCE: f64 = 0.04;
/// ... at least this high above the push height (m).
pub const TRAVEL_OVER_PUSH: f64 = 0.06;
/// Approach: at the pusher spot within this distance (m) ...
pub const AT_SPOT_TOL: f64 = 0.006;
/// ... or after this many control steps.
pub const APPROACH_TIMEOUT: u32 = 120;
/// Approach speed (m/s).
pub const APPROACH_SPEED: f64 = 0.6;

/// Inside the target region: the object's origin this far inside its edges (m) ...
pub const INSIDE_MARGIN: f64 = 0.012;
/// ... or this fraction of its half extent, if less.
pub const INSIDE_MARGIN_FRACTION: f64 = 0.4;
/// At a target point (not a region): within this distance (m).
pub const GOAL_TOL: f64 = 0.015;
/// Push timeout (control steps).
pub const PUSH_TIMEOUT: u32 = 200;
/// A push that has moved the object less than this (m) ...
pub const STALL_DIST: f64 = 0.005;
/// ... in this many control steps since its direction was chosen tries another direction.
pub const STALL_STEPS: u32 = 25;
/// A turned push looks for a smaller turn after this many control steps ...
pub const STRAIGHTEN_AFTER: u32 = 15;
/// ... and then every this many.
pub const STRAIGHTEN_EVERY: u32 = 5;
/// The pusher aims this far into the object (m).
pub const PRESS: f64 = 0.015;
/// A hand this far off the line behind the object (m) goes back behind it first ...
pub const LATERAL_TOL: f64 = 0.02;
/// ... to a spot this much further back (m), so as not to drag the object along.
pub const REPOSITION_BACK: f64 = 0.02;
/// Push speed (m/s).
pub const PUSH_SPEED: f64 = 0.12;

/// Retreat this far up (m) ...
pub const RETREAT_RISE: f64 = 0.08;
/// ... until within this distance (m) ...
pub const RETREAT_TOL: f64 = 0.015;
/// ... or after this many control steps.
pub const RETREAT_TIMEOUT: u32 = 30;
/// Retreat speed (m/s).
pub const RETREAT_SPEED: f64 = 0.3;
