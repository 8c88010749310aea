//! `place`: the release pose, the way there, lowering, release and retreat; where in a
//! region an object goes; the side entry into a cavity.

// ---- the plan ----------------------------------------------------------------------------

/// A hand whose approach axis has a vertical component below this (its cosine to the
/// vertical) is held horizontally: a handle grasp, which slides the object in sideways.
pub const HORIZONTAL_HAND: f64 = 0.4;
/// The object is released this high above its support (m): the "~1 cm above the support"
/// of the place contract.
pub const RELEASE_HEIGHT: f64 = 0.008;
/// The gripper clears everything but the object by this much at the goal (m).
pub const FLOOR_MARGIN: f64 = 0.006;
/// The way to the goal is checked this wide on each side (m) ...
pub const PATH_PAD: f64 = 0.06;
/// ... and travelled with the object's lowest point this high over it (m) ...
pub const TRAVEL_CLEARANCE: f64 = 0.035;
/// ... at least this high above the release height (m).
pub const TRAVEL_OVER_RELEASE: f64 = 0.04;
/// After the release the hand goes this far up (m).
pub const RETREAT_RISE: f64 = 0.09;

/// An object fits a region box when its footprint's half extents exceed the box's by at
/// most this (m).
pub const FIT_SLACK: f64 = 1e-3;
/// An object whose footprint extents differ by less than this (m) is round: any turn of
/// the hand keeps it inside a region it fits.
pub const ROUND_TOL: f64 = 0.01;
/// Into a container, the hand is tried turned by multiples of a quarter turn divided by
/// this (15 degrees, git c555bed) up to a quarter turn either way ...
pub const HAND_TURN_DIVISIONS: u32 = 6;
/// ... and a turn is taken only if it lets the gripper go at least this much lower (m).
pub const HAND_TURN_GAIN: f64 = 0.005;
/// The support is looked for under a disc of the object's bottom radius, at least this
/// radius (m).
pub const MIN_FOOT_RADIUS: f64 = 0.01;
/// The part of an object within this height of its bottom is what it stands on (m).
pub const BOTTOM_BAND: f64 = 0.01;

// ---- lift, carry, lower, release, retreat --------------------------------------------------

/// The goal follows the object's swing in the grasp only once the hand is turned to within
/// this of its planned orientation (rad).
pub const TRACK_TURN_TOL: f64 = 0.1;
/// Dropped: the fingers closer than this (m) ...
pub const DROP_OPENING: f64 = 0.0008;
/// ... or the object this far from where it sat in the hand (m).
pub const DROP_SHIFT: f64 = 0.04;

/// Lift: done within this distance below the travel height (m) ...
pub const LIFT_TOL: f64 = 0.015;
/// ... or after this many control steps.
pub const LIFT_TIMEOUT: u32 = 40;
/// Lift speed (m/s).
pub const LIFT_SPEED: f64 = 0.5;
/// Carry: above the goal within this distance (m) ...
pub const CARRY_TOL: f64 = 0.01;
/// ... with the hand turned to within this (rad) ...
pub const CARRY_TURN_TOL: f64 = 0.05;
/// ... or after this many control steps.
pub const CARRY_TIMEOUT: u32 = 120;
/// Carry speed (m/s).
pub const CARRY_SPEED: f64 = 0.7;

/// Lowering: a control step that lowers the hand by less than this (m) stalls ...
pub const LOWER_PROGRESS: f64 = 0.001;
/// ... and this many stalled steps in a row ...
pub const LOWER_STALL_STEPS: u32 = 3;
/// ... after at least this many steps of lowering end it.
pub const LOWER_MIN_STEPS: u32 = 5;
/// Lowering ends with the hand this close to the goal (m) ...
pub const AT_GOAL_TOL: f64 = 0.005;
/// ... or the object's lowest point this close above its support (m): it slipped in the
/// grasp and is down sooner than planned; pressing on would push thin walls through a thin
/// floor (git 36b1da1, 7718605) ...
pub const LANDED_TOL: f64 = 0.003;
/// ... or after this many control steps.
pub const LOWER_TIMEOUT: u32 = 60;
/// Lowering: fast while the hand is more than this above the goal (m) ...
pub const LOWER_FAST_ABOVE: f64 = 0.04;
/// ... at this speed (m/s) ...
pub const LOWER_FAST_SPEED: f64 = 0.35;
/// ... then at this speed (m/s) ...
pub const LOWER_SPEED: f64 = 0.12;
/// ... and into a container the last this many metres slowly: a thin-walled object pressed
/// onto a thin floor by the moving hand can be pushed through it (a bowl through a drawer's
/// floor; bottom-drawer task 10/10, git 7718605) ...
pub const LOWER_SLOW_BELOW: f64 = 0.02;
/// ... at this speed (m/s).
pub const LOWER_SLOW_SPEED: f64 = 0.05;

/// The release opens the fingers over this many control steps ...
pub const RELEASE_STEPS: u32 = 6;
/// ... lowering the gripper command by this much per step: a snap open kicks light
/// objects (git 40deebb, "gentle release").
pub const RELEASE_RATE: f64 = 0.5;
/// Speed cap while releasing, the hand held where it is (m/s).
pub const HOLD_SPEED: f64 = 0.05;
/// Retreat: done within this distance of the retreat point (m) ...
pub const RETREAT_TOL: f64 = 0.015;
/// ... with the hand turned to within this (rad, after a side entry) ...
pub const RETREAT_TURN_TOL: f64 = 0.1;
/// ... or after this many control steps ...
pub const RETREAT_TIMEOUT: u32 = 30;
/// ... or, after a side entry (the hand turning down again), this many.
pub const SIDE_RETREAT_TIMEOUT: u32 = 50;
/// Retreat speed (m/s).
pub const RETREAT_SPEED: f64 = 0.4;

// ---- where in a region -----------------------------------------------------------------

/// Side by side: the axis with the most slack is taken, counting this gap between
/// neighbours (m) ...
pub const SLOT_SLACK_GAP: f64 = 0.008;
/// ... and neighbours are this far apart where the box has room (m): a held object swings
/// a little as it is lowered past the one already there (the second moka pot, lowered 8 mm
/// from the first, caught it and toppled; git 811d4c8) ...
pub const SLOT_GAP: f64 = 0.025;
/// ... the outer ones at least this far inside the box's ends (m).
pub const SLOT_END_MARGIN: f64 = 0.004;
/// Boxes starting higher than this above a region's floor are overhead (a cabinet's body
/// over a drawer, the drawer above's handle); the ones crossing that height are walls (m).
pub const OVERHEAD_ABOVE: f64 = 0.02;
/// Room wanted around the footprint of an object lowered in: a swinging object needs some
/// (m; git b15de65).
pub const OPEN_SPARE: f64 = 0.015;
/// Candidate points per side of the region's box when the start point has not that room.
pub const OPEN_GRID: u32 = 24;
/// A candidate counts as having as much room as the best one within this (m).
pub const OPEN_ROOM_TOL: f64 = 1e-4;
/// The trace lists the boxes within this gap of the chosen footprint (m).
pub const OPEN_TRACE_NEAR: f64 = 0.02;

// ---- side entry --------------------------------------------------------------------------

/// Side entry detection: the region's footprint sampled over this fraction of its half
/// extents (7 x 7 points).
pub const SIDE_SAMPLE_SPREAD: f64 = 0.9;
/// Body boxes reaching below the region's floor plus this (m) stand in the footprint
/// (walls), and only boxes above it count as a ceiling.
pub const SIDE_FLOOR_BAND: f64 = 0.03;
/// A ceiling is at most this high above the region's floor (m).
pub const SIDE_CEILING_MAX: f64 = 0.25;
/// The open side is probed by rays up to this far below the ceiling (m) ...
pub const SIDE_RAY_BELOW_CEILING: f64 = 0.02;
/// ... from these points across each face (fractions of its half width) ...
pub const SIDE_RAY_ACROSS: [f64; 5] = [-0.6, -0.3, 0.0, 0.3, 0.6];
/// ... at these heights (fractions of the probed height) ...
pub const SIDE_RAY_HEIGHTS: [f64; 3] = [0.25, 0.5, 0.75];
/// ... stepping outward by this much (m; the back wall is looked for in the same steps) ...
pub const SIDE_RAY_STEP: f64 = 0.005;
/// ... this many steps (6 cm) ...
pub const SIDE_RAY_STEPS: u32 = 12;
/// ... and the least blocked face is open if at most this many of its 15 rays meet the
/// body.
pub const SIDE_MAX_BLOCKED: u32 = 3;
/// The back wall is looked for this far beyond the region's larger extent (m).
pub const SIDE_BACK_REACH: f64 = 0.05;

/// Side entry plan: the object this far short of the back wall (m) ...
pub const SIDE_BACK_GAP: f64 = 0.015;
/// ... and the hand's front (the finger roots, this far behind the TCP, m) ...
pub const FINGER_ROOTS: f64 = 0.045;
/// ... at least this far out of the opening (m).
pub const SIDE_OPENING_GAP: f64 = 0.005;
/// The goal at least this far inside the region's front (m), or no side entry.
pub const SIDE_MIN_DEPTH: f64 = 0.01;
/// Lateral clearance: the object's box, widened by this on each side (m), must meet no
/// body box ...
pub const SIDE_LATERAL_PAD: f64 = 0.005;
/// ... checked from this high above the cavity's floor (m) ...
pub const SIDE_CHECK_LIFT: f64 = 0.01;
/// ... on lateral lines this far apart (m) ...
pub const SIDE_LATERAL_STEP: f64 = 0.005;
/// ... this many on each side of the region's centre line.
pub const SIDE_LATERAL_LINES: i32 = 40;
/// The object must pass under the ceiling by this much (m).
pub const SIDE_CEILING_GAP: f64 = 0.004;
/// The entry point: the object's front this far outside the opening (m).
pub const SIDE_ENTRY_MARGIN: f64 = 0.03;

/// Down in front of the opening: within this distance of the entry point (m) ...
pub const ENTRY_TOL: f64 = 0.006;
/// ... or after this many control steps.
pub const ENTRY_TIMEOUT: u32 = 60;
/// The slide in: a control step moving the hand in by less than this (m) stalls ...
pub const SLIDE_PROGRESS: f64 = 0.0008;
/// ... and this many stalled steps in a row ...
pub const SLIDE_STALL_STEPS: u32 = 4;
/// ... after at least this many steps end it, as does being at the goal, or ...
pub const SLIDE_MIN_STEPS: u32 = 6;
/// ... this many control steps.
pub const SLIDE_TIMEOUT: u32 = 80;
/// Slide speed (m/s).
pub const SLIDE_SPEED: f64 = 0.1;
/// Backing out of the opening: within this distance of the entry point (m) ...
pub const BACK_OUT_TOL: f64 = 0.01;
/// ... or after this many control steps.
pub const BACK_OUT_TIMEOUT: u32 = 40;
/// Backing-out speed (m/s).
pub const BACK_OUT_SPEED: f64 = 0.2;

// ---- rotate --------------------------------------------------------------------------------

/// Rotate: the quarter turn is done within this (rad) ...
pub const TWIST_TOL: f64 = 0.05;
/// ... or after this many control steps.
pub const TWIST_TIMEOUT: u32 = 40;
/// Speed cap while turning, the hand held where it is (m/s).
pub const TWIST_SPEED: f64 = 0.05;
