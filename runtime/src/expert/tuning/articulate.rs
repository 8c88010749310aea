//! `open` / `close` / `turn_on` / `turn_off`: joint goals, the drawer and hinge machines,
//! and the preparations (a drawer pulled out fully, an object moved out of its way).

// ---- goals -------------------------------------------------------------------------------

/// A drawer to be widened stops this short of its joint's limit (m) ...
pub const FULL_STOP_SLIDE: f64 = 0.004;
/// ... a door to be widened this short (rad): pressed onto the stop, a door springs back.
pub const FULL_STOP_HINGE: f64 = 0.15;
/// A widened drawer counts as there within this (m) ...
pub const FULL_SLACK_SLIDE: f64 = 0.003;
/// ... a widened door within this (rad).
pub const FULL_SLACK_HINGE: f64 = 0.05;
/// Otherwise the goal is past the threshold by this fraction of the rest of the joint's
/// range ...
pub const PAST_THRESHOLD: f64 = 0.1;
/// ... counting at least this much range (m or rad) ...
pub const MIN_RANGE: f64 = 0.01;
/// ... and staying this far inside the joint's limits (m or rad).
pub const RANGE_MARGIN: f64 = 0.002;

// ---- preparations ------------------------------------------------------------------------

/// Clearing a drawer's way: the drawer's footprint widened by this for the hand beside the
/// object's rim (m).
pub const HAND_ROOM: f64 = 0.04;
/// The object's radius counts as at least this (m).
pub const CLEAR_MIN_RADIUS: f64 = 0.02;
/// A spot must be this far inside the table's edges, beyond the object's radius (m).
pub const TABLE_EDGE: f64 = 0.05;
/// Spots on rings this far apart (m) ...
pub const RING_STEP: f64 = 0.03;
/// ... this many rings ...
pub const RINGS: u32 = 8;
/// ... this many directions on each.
pub const RING_DIRECTIONS: u32 = 16;
/// A spot is free when nothing but the table is under a disc this much wider than the
/// object (m).
pub const FREE_MARGIN: f64 = 0.015;
/// The arm's reach is checked this high above the object's top at the spot (m) ...
pub const REACH_ABOVE: f64 = 0.05;
/// ... and its reach cost weighs this much against the distance (m per unit of cost).
pub const REACH_WEIGHT: f64 = 10.0;

// ---- drawers -------------------------------------------------------------------------------

/// The point before a drawer's handle is this far in front of it (m); the horizontal
/// hand's roll is chosen by the reach there.
pub const HANDLE_BACKOFF: f64 = 0.09;
/// Pushing shut: the fingers' leading edge this far in front of the handle's face (m) ...
pub const PUSH_GAP: f64 = 0.004;
/// ... clear of everything but the drawer by this much (m) ...
pub const PUSH_FLOOR_MARGIN: f64 = 0.004;
/// ... coming in from this far in front (m).
pub const PUSH_BACKOFF: f64 = 0.04;
/// The way to a drawer (and to a door's or knob's lever) is checked this wide on each
/// side (m).
pub const PATH_PAD: f64 = 0.05;
/// Travel to a drawer: the TCP this high over the path's obstacles (m).
pub const DRAWER_TRAVEL_CLEARANCE: f64 = 0.06;
/// The hand turns while high until within this of its orientation (rad), then comes in
/// level with the handle.
pub const TURN_HIGH_TOL: f64 = 0.2;
/// At the point before the handle: within this distance (m) ...
pub const DRAWER_AT_PRE_TOL: f64 = 0.01;
/// ... and this turn (rad).
pub const DRAWER_AT_PRE_TURN_TOL: f64 = 0.05;
/// Approach timeout (control steps) for drawers, doors and knobs: then give up.
pub const APPROACH_TIMEOUT: u32 = 160;
/// Pulling: each finger this far open around the bar (m).
pub const PULL_OPENING: f64 = 0.02;
/// Approach speed (m/s).
pub const APPROACH_SPEED: f64 = 0.6;
/// Engaging the handle: within this distance (m) ...
pub const ENGAGE_TOL: f64 = 0.004;
/// ... or after this many control steps.
pub const ENGAGE_TIMEOUT: u32 = 40;
/// Engaging speed (m/s).
pub const ENGAGE_SPEED: f64 = 0.12;
/// Speed cap while closing on the bar (m/s).
pub const GRIP_SPEED: f64 = 0.05;
/// Moving the drawer: timeout (control steps) ...
pub const DRAWER_MOVE_TIMEOUT: u32 = 120;
/// ... pressing this much further when pushing (m) ...
pub const PUSH_PRESS: f64 = 0.01;
/// ... at this speed (m/s).
pub const MOVE_SPEED: f64 = 0.1;
/// Releasing the handle takes this many control steps ...
pub const RELEASE_STEPS: u32 = 4;
/// ... at this speed cap, the hand held where it is (m/s).
pub const HOLD_SPEED: f64 = 0.05;
/// Then the hand backs off the handle this far (m).
pub const DRAWER_BACK_OFF: f64 = 0.07;

// ---- hinges --------------------------------------------------------------------------------

/// The contact point on a lever is this fraction of the way out from the axis ...
pub const LEVER_REACH: f64 = 0.7;
/// ... of a lever reaching at least this far (m).
pub const MIN_LEVER_RADIUS: f64 = 0.02;
/// The fingers this far off the lever's face (m) ...
pub const STANDOFF_GAP: f64 = 0.004;
/// ... clear of everything but the lever by this much (m) ...
pub const LEVER_FLOOR_MARGIN: f64 = 0.004;
/// ... at least this high above the lever's bottom (m) ...
pub const LEVER_BOTTOM: f64 = 0.01;
/// ... coming in from this far before the contact (m).
pub const LEVER_BACKOFF: f64 = 0.04;
/// Travel to a lever: the finger tips this high over the path's obstacles (m) ...
pub const LEVER_TRAVEL_CLEARANCE: f64 = 0.04;
/// ... at least this high above the contact height (m).
pub const LEVER_TRAVEL_OVER: f64 = 0.05;
/// At the point before the contact: within this distance (m) ...
pub const LEVER_AT_PRE_TOL: f64 = 0.008;
/// ... and this turn (rad).
pub const LEVER_AT_PRE_TURN_TOL: f64 = 0.06;
/// Over the point before the contact (within this, m) with the hand turned more than ...
pub const TURNING_NEAR: f64 = 0.015;
/// ... this (rad) still: the hand waits at height (a long hand still turning sweeps into
/// the door) ...
pub const TURNING_TOL: f64 = 0.15;
/// ... and after this many steps the closing axis is flipped half a turn (the wrist at its
/// limit the one way; git 1ac99e1).
pub const FLIP_AFTER: u32 = 15;
/// Moving the lever: timeout (control steps) ...
pub const LEVER_MOVE_TIMEOUT: u32 = 160;
/// ... pressing this far into the lever along the arc (m).
pub const LEVER_PRESS: f64 = 0.02;
/// Then the hand backs off the lever this far (m).
pub const LEVER_BACK_OFF: f64 = 0.04;

// ---- backing off and up (drawers and hinges) -----------------------------------------------

/// Backing off: within this distance (m) ...
pub const BACK_TOL: f64 = 0.01;
/// ... or after this many control steps (a drawer) ...
pub const DRAWER_BACK_TIMEOUT: u32 = 25;
/// ... or this many (a lever).
pub const LEVER_BACK_TIMEOUT: u32 = 20;
/// Backing-off speed (m/s).
pub const BACK_SPEED: f64 = 0.2;
/// Then up this far (m) ...
pub const UP_RISE: f64 = 0.08;
/// ... until within this distance (m) ...
pub const UP_TOL: f64 = 0.015;
/// ... or after this many control steps.
pub const UP_TIMEOUT: u32 = 25;
/// Speed going up (m/s).
pub const UP_SPEED: f64 = 0.3;
