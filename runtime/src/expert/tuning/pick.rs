//! `pick`: grasp choice, pre-grasp point, approach, descent, closing, lift check, retries.

/// A handle grasp's roll of the hand keeps the wrist's link origins at least this high
/// over the table (m): the links are 5 cm thick (git 1ac99e1).
pub const WRIST_MIN_HEIGHT: f64 = 0.06;
/// Reach cost added to a handle grasp whose wrist would be lower than that.
pub const WRIST_LOW_COST: f64 = 1.0;
/// A handle grasp only where the arm reaches it this well (the IK residual plus the
/// joint-limit penalty of `Model::reach`).
pub const HANDLE_MAX_REACH_COST: f64 = 0.01;
/// The first this many plans of a pick may use the handle; the last retry falls back to
/// the ordinary grasps.
pub const HANDLE_TRIES: u32 = 3;
/// A pick gives up after this many retries (so it plans at most one more time than this).
pub const MAX_RETRIES: u32 = 3;

/// Pre-grasp of a handle: this far behind the grasp along the approach (m).
pub const HANDLE_BACKOFF: f64 = 0.07;
/// The path to the pre-grasp point is checked this wide on each side (m).
pub const PATH_PAD: f64 = 0.06;
/// Handle approach: travel with the finger tips this high over the path's obstacles (m) ...
pub const HANDLE_TRAVEL_CLEARANCE: f64 = 0.06;
/// ... at least this high above the grasp (m) ...
pub const HANDLE_TRAVEL_MIN_RISE: f64 = 0.1;
/// ... and not lower than the TCP is now, up to this high above the grasp (m).
pub const HANDLE_TRAVEL_KEEP: f64 = 0.2;

/// Top-down pre-grasp: the gripper's floor there is computed with this margin (m).
pub const PRE_FLOOR_MARGIN: f64 = 0.01;
/// Top-down pre-grasp: this high above the grasp (m) ...
pub const PRE_GRASP_RISE: f64 = 0.08;
/// ... with the finger tips at least this high over the object's top (m) ...
pub const PRE_OVER_TOP: f64 = 0.03;
/// ... and the gripper at least this high over its floor (m).
pub const PRE_OVER_FLOOR: f64 = 0.02;
/// Top-down approach: travel with the finger tips this high over the path's obstacles (m) ...
pub const TRAVEL_CLEARANCE: f64 = 0.04;
/// ... and not lower than the TCP is now, up to this high above the pre-grasp point (m).
pub const TRAVEL_KEEP: f64 = 0.1;

/// At the pre-grasp point: within this distance (m) ...
pub const AT_PRE_TOL: f64 = 0.012;
/// ... and this turn of the hand (rad).
pub const AT_PRE_TURN_TOL: f64 = 0.06;
/// Control steps at the pre-grasp point with the hand not turning (the wrist's joint 7 at
/// its limit) after which the grasp with the fingers swapped is taken, half a turn away the
/// other way (LIVING_ROOM_SCENE5 6/10 -> 10/10, git 32919ea).
pub const SWAP_AFTER: u32 = 20;
/// Approach timeout (control steps), then a retry.
pub const APPROACH_TIMEOUT: u32 = 120;
/// Approach speed (m/s).
pub const APPROACH_SPEED: f64 = 0.8;

/// At the grasp point: within this distance (m).
pub const AT_GRASP_TOL: f64 = 0.004;
/// Descent timeout (control steps), then the fingers close where they are.
pub const DESCEND_TIMEOUT: u32 = 40;
/// The descent slows down for the last this many metres ...
pub const DESCEND_SLOW_BELOW: f64 = 0.03;
/// ... from this speed (m/s) ...
pub const DESCEND_SPEED: f64 = 0.4;
/// ... to this one (m/s).
pub const DESCEND_SLOW_SPEED: f64 = 0.15;

/// Fingers closed narrower than this (m) hold nothing: a miss, retried.
pub const EMPTY_OPENING: f64 = 0.0015;
/// Speed cap while closing (m/s), holding the grasp point.
pub const CLOSE_SPEED: f64 = 0.1;

/// Lift this high above the grasp (m) before the pick is done.
pub const LIFT_HEIGHT: f64 = 0.10;
/// After this much of the lift (m) the object must be following the hand ...
pub const LIFT_CHECK: f64 = 0.05;
/// ... having risen more than this fraction of the hand's rise ...
pub const FOLLOW_RATIO: f64 = 0.6;
/// ... with the fingers still wider apart than this (m); otherwise a retry.
pub const HOLD_MIN_OPENING: f64 = 0.0012;
/// The lift is done this short of its height (m).
pub const LIFT_TOL: f64 = 0.02;
/// Lift timeout (control steps), then a retry.
pub const LIFT_TIMEOUT: u32 = 40;
/// Lift speed (m/s).
pub const LIFT_SPEED: f64 = 0.3;

/// A retry backs up, the fingers open, for at least this many control steps ...
pub const RETRY_MIN_STEPS: u32 = 8;
/// ... until within this distance below the pre-grasp height (m) ...
pub const RETRY_TOL: f64 = 0.02;
/// ... or for this many control steps at most.
pub const RETRY_TIMEOUT: u32 = 30;
/// Speed of the backing up (m/s).
pub const RETRY_SPEED: f64 = 0.3;
