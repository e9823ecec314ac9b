#![doc = include_str!("../README.md")]

pub mod config;
pub mod correct;
pub mod dialect;
pub mod error;
pub mod export;
pub mod fanuc;
pub mod inform;
pub mod krl;
pub mod lex;
pub mod limits;
pub mod model;
pub mod path;
pub mod rapid;
pub mod rewrite;
pub mod show;
pub mod urscript;

pub use correct::{
    Corrected, CorrectedFile, CorrectionInput, CorrectionOptions, GivenPose, Mode, MotionVerdict,
    Note, Scope, Verdict, check_given_poses, correct, correct_motions, correct_motions_to_poses,
    correct_taking_motions, correct_to_poses, correct_with_reached, motions_in_scope,
    registered_work_object,
};
pub use dialect::{
    Dialect, DialectRef, Notation, all_dialects, dialect_by_name, load_program, notations,
    parse_program, select_dialect,
};
pub use error::{Location, PoseMismatch, ProgramError, Result};
pub use export::{Export, export};
pub use model::{
    CallFrame, CartesianTarget, Configuration, FrameRef, FrameSource, Increment, IncrementFrame,
    JointTarget, Motion, MotionForm, MoveKind, NotUnderstood, NumberField, ParameterFrames,
    PoseDecl, PoseEncoding, Program, SourceFile, Span, Target, TargetOffset,
};
pub use path::{
    Arc, NOT_REACHED, PathMotion, base_path, in_execution_order, joint_target_problem, to_csv,
};
pub use rewrite::{ByteEdit, NumberEdit, apply_edits};
pub use show::ProgramJson;
