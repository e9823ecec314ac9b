#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod batch;
mod branch;
mod check;
mod error;
mod params;
mod path;
mod sampling;
mod tool_axis;
mod tune;
mod verdict;

pub use batch::{BatchJob, follow_batch};
pub use branch::{
    BranchCandidate, BranchSearch, distinct_solutions, regenerate_best_branch,
    regenerate_best_branch_with,
};
pub use check::{
    MAX_COMMANDED_JOINT, Regeneration, Sample, Start, commanded_joints, follow_path,
    follow_path_with,
};
pub use error::{PathError, Result};
pub use params::{
    MAX_SAMPLES_PER_PATH, MIN_STEP_ANGLE_RAD, MIN_STEP_LENGTH_M, Params, ParamsRule,
    W0_FRACTION_OF_MEDIAN, W0Basis, WRIST_FLIP_ANGLE_RAD, WRIST_FLIP_TRAVEL_M,
};
pub use path::{MoveType, Path, Tag, Waypoint};
pub use sampling::LinearMove;
pub use tool_axis::{
    MAX_TOOL_AXIS_CANDIDATES, MAX_TOOL_AXIS_KNOTS, MAX_TOOL_AXIS_NODES, MAX_TOOL_AXIS_SAMPLES,
    ProfileKnot, SegmentRotation, ToolAxisOutcome, ToolAxisParams, ToolAxisRotation,
    ToolAxisSearch, measure_tool_axis_free, regenerate_tool_axis_free, search_tool_axis,
};
pub use tune::{TradeoffRow, TuneConfig, TuneResult, tune};
pub use verdict::{
    ApproachCheck, JointSpeedExcess, Reason, SegmentVerdict, SingularRegion, Verdict,
    WaypointVerdict, WristFlip, approach_checks, sample_has_reason, sample_reasons,
};
