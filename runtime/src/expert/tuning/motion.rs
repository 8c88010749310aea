//! Motion shared by every skill: the servo, travel over obstacles, the fingers closing,
//! and the expert's smoothing of its commands.

/// Finger tip below the TCP (m).
pub const TIP: f64 = 0.0086;
/// Pitch of the hand when pushing: a drawer shut (finger tips leading) or an object along
/// the table (finger tips trailing) (rad). For the push along the table, 0.6 took
/// push_the_plate_to_the_front_of_the_stove from 24/40 to 74/80 seeds (git 802332b).
pub const PUSH_PITCH: f64 = 0.6;

/// Gripper command that closes the fingers.
pub const CLOSE: f64 = 1.0;
/// Gripper command that opens the fingers.
pub const OPEN: f64 = -1.0;

/// Proportional gain of the servo on the position error (the fraction of the remaining
/// error commanded per control step near the goal; far from it the speed cap rules).
pub const SERVO_GAIN: f64 = 0.7;
/// Proportional gain of the servo on the orientation error (fraction per control step).
pub const SERVO_TURN_GAIN: f64 = 0.6;
/// The servo's turn per control step at most this fraction of the action's full rotation
/// (`MAX_DROT`).
pub const SERVO_TURN_CAP: f64 = 0.6;

/// A straight path is checked for obstacles in pieces of this length (m), so that a
/// diagonal path is not inflated to its bounding box.
pub const PATH_PIECE: f64 = 0.05;
/// Travel: within this horizontal distance of the goal (m) the hand goes straight to it.
pub const TRAVEL_NEAR: f64 = 0.015;
/// Travel: the hand rises until within this distance of the travel height (m) before it
/// moves across (a little lateral motion is fine once clear).
pub const TRAVEL_RISE_TOL: f64 = 0.015;

/// The fingers count as still while the opening changes by less than this per control
/// step (m).
pub const FINGERS_STILL: f64 = 0.0008;
/// Closing takes at least this many control steps ...
pub const FINGERS_MIN_STEPS: u32 = 4;
/// ... and is over once the fingers were still this many steps in a row ...
pub const FINGERS_STILL_STEPS: u32 = 2;
/// ... or after this many steps.
pub const FINGERS_TIMEOUT: u32 = 16;

/// The largest increase of a commanded motion component from one control step to the next
/// (in action units; slowing down is not limited): a smooth start, since light objects
/// held by friction do not like jerks (git 7b7fb60, "smoothed starts").
pub const MAX_ACTION_DELTA: f32 = 0.2;

/// The arm's reach of a pose (`Model::reach`): inverse kinematics with at most this many
/// iterations ...
pub const REACH_IK_ITERS: usize = 60;
/// ... its residual counting the orientation error at this weight (m per rad) ...
pub const REACH_ROT_WEIGHT: f64 = 0.1;
/// ... plus, for every joint nearer than this to a limit (rad) ...
pub const REACH_LIMIT_MARGIN: f64 = 0.15;
/// ... this cost per radian nearer.
pub const REACH_LIMIT_COST: f64 = 0.05;
