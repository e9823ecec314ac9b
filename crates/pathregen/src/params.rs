//! Parameters of the feasibility check, with their documented defaults.

use nalgebra::{Matrix6xX, Vector6};
use robocal_ik::{
    Damping, ErrorMeasure, StepInfo, StepRule, StepRuleKind, TaskWeights, WeightedDls,
};
use robocal_kinematics::Robot;
use robocal_kinematics::sym6::JjtFactor;

use crate::error::{PathError, Result};

/// The most samples one path check makes (all segments together; at about 1.5 million
/// samples per second this is a few seconds of work, and about 3 GB of records). A path that
/// needs more is rejected before sampling, naming the segment.
pub const MAX_SAMPLES_PER_PATH: usize = 10_000_000;

/// The smallest interpolation step of a linear move, m (0.001 mm): far below any robot's
/// repeatability.
pub const MIN_STEP_LENGTH_M: f64 = 1e-6;

/// The smallest interpolation step of orientations and joint moves, rad (about 0.00006 deg).
pub const MIN_STEP_ANGLE_RAD: f64 = 1e-6;

/// The default `W0` as a fraction of the robot's median manipulability
/// ([`Robot::reference_manipulability`]). The thesis damps below `W0 = 0.01` on its robot
/// (the Neuromeka Indy7), whose median `W` over its joint space is 0.0162: its threshold is
/// 0.62 of the median. Stated as that fraction, the thesis's choice carries over to every
/// robot: `W` grows with the cube of the arm's size, so the absolute 0.01 is far above the
/// median of a small arm and never reached by a large one (a 2.6 m arm has `W` near 1 in
/// ordinary poses and below 0.01 only within a fraction of a degree of a singularity).
pub const W0_FRACTION_OF_MEDIAN: f64 = 0.62;

/// The default largest turn of one joint, beyond the tool's own rotation, over
/// [`WRIST_FLIP_TRAVEL_M`] of TCP travel before it counts as a wrist flip: 90 deg. Near a
/// wrist singularity (J5 = 0 on a 6-axis arm) J4 and J6 turn in opposite directions by up to
/// 180 deg while the tool barely turns; no programmed process motion asks for a quarter turn
/// of a joint that the tool does not make itself within 200 mm.
pub const WRIST_FLIP_ANGLE_RAD: f64 = std::f64::consts::FRAC_PI_2;

/// The default window of TCP travel of the wrist-flip check, m (200 mm).
pub const WRIST_FLIP_TRAVEL_M: f64 = 0.2;

/// How the `W0` of a check was chosen (stated in `report.json` and the summaries).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum W0Basis {
    /// An absolute value given by the caller (a flag, a cell file's `w0`, the thesis's table),
    /// or the library's default 0.01.
    Absolute,
    /// [`W0_FRACTION_OF_MEDIAN`] (`fraction`) of the robot's median `W` (`median_w`) over
    /// `samples` seeded joint samples ([`Robot::reference_manipulability`]).
    RelativeToRobot {
        /// The robot's median `W`.
        median_w: f64,
        /// The fraction taken.
        fraction: f64,
        /// Joint samples behind the median.
        samples: usize,
    },
}

impl W0Basis {
    /// How `w0` was derived, in words: `given` or `0.62 x the robot's median W 0.0162 (4096
    /// joint samples)`.
    pub fn describe(&self) -> String {
        match self {
            W0Basis::Absolute => "given".to_string(),
            W0Basis::RelativeToRobot {
                median_w,
                fraction,
                samples,
            } => format!(
                "{fraction} x the robot's median W {median_w:.4} over {samples} joint samples"
            ),
        }
    }
}

/// Everything the check and the regeneration can be tuned by. SI units throughout.
///
/// The defaults are the thesis's case-study values where it states them (`W0 = 0.01`, which
/// [`Params::with_w0_relative_to`] restates relative to another robot,
/// `mu0 = 0.1`, section 4.1-4.2) and engineering choices where it does not (tolerances below a
/// typical industrial robot's repeatability of 0.02-0.05 mm, the interpolation step of the
/// issue: 1 mm / 0.5 deg).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Params {
    /// The IK step rule `J*` of eq 3.18, by name (`wdls` by default: weighted DLS with identity
    /// weights and eq 3.17 damping). The two rules with eq 3.17 damping (`wdls`, `dls-manip`)
    /// damp with [`Params::w0`] and [`Params::mu0`]; every other rule keeps the parameters
    /// [`StepRuleKind::description`] states. [`Params::step_rule`] builds it.
    #[serde(serialize_with = "ser_rule")]
    pub rule: StepRuleKind,
    /// Manipulability below which damping starts and a sample counts as near-singular
    /// (eq 3.17). Default 0.01 (SI, thesis case study).
    pub w0: f64,
    /// How [`Params::w0`] was chosen: [`W0Basis::Absolute`] by default,
    /// [`W0Basis::RelativeToRobot`] after [`Params::with_w0_relative_to`].
    pub w0_basis: W0Basis,
    /// Damping at `W = 0` (eq 3.17). Default 0.1 (thesis case study).
    pub mu0: f64,
    /// Closed-loop gain `K` of `dq = J* K e` (eq 3.18). With one IK iteration per step of
    /// unit length, `K = 1` is the Newton step and `0 < K < 2` is stable (the discrete form of
    /// Falco and Natale's `K < 2 / T_s` with `T_s = 1`). Default 1.
    pub gain: f64,
    /// Position tolerance `epsilon` of a sample: the IK loop stops below it and a sample
    /// within it follows the path. Default 1e-5 m (0.01 mm).
    pub position_tolerance_m: f64,
    /// Rotation tolerance of a sample. Default 1e-4 rad (0.0057 deg).
    pub rotation_tolerance_rad: f64,
    /// Maximum IK iterations per sample `M` (Algorithm 1). Default 50.
    pub max_iterations: usize,
    /// Maximum IK iterations for the end configuration of a joint move and for the start
    /// waypoint, which are solved from farther away. Default 2000.
    pub max_iterations_far: usize,
    /// Interpolation step of linear moves, position. Default 1e-3 m.
    pub step_length_m: f64,
    /// Interpolation step of linear moves, orientation. Default 0.5 deg.
    pub step_angle_rad: f64,
    /// Largest joint increment between samples of a joint move. Default 0.5 deg.
    pub joint_move_step_rad: f64,
    /// Largest allowed position deviation of the regenerated path from the desired one.
    /// Default 1e-3 m.
    pub max_deviation_position_m: f64,
    /// Largest allowed rotation deviation. Default 1 deg.
    pub max_deviation_rotation_rad: f64,
    /// Largest joint step between consecutive samples of a linear move before it counts as a
    /// joint jump (configuration flip). Default 0.05 rad (2.9 deg): a regular 1 mm sample
    /// moves a 6-axis arm's joints by a few hundredths of a degree.
    pub max_joint_step_rad: f64,
    /// Largest turn of one revolute joint beyond the tool's own rotation within
    /// [`Params::wrist_flip_travel_m`] of TCP travel along linear moves before the samples
    /// count as a `wrist-flip`. Default [`WRIST_FLIP_ANGLE_RAD`] (90 deg).
    pub wrist_flip_angle_rad: f64,
    /// The TCP travel window of the wrist-flip check. Default [`WRIST_FLIP_TRAVEL_M`]
    /// (0.2 m).
    pub wrist_flip_travel_m: f64,
    /// Length tolerance of an approach segment. Default 1e-4 m.
    pub approach_length_tolerance_m: f64,
    /// Direction tolerance of an approach segment. Default 1e-3 rad.
    pub approach_angle_tolerance_rad: f64,
    /// How the IK error `e` is formed: geometric (default) or the thesis's RPY difference.
    #[serde(serialize_with = "ser_measure")]
    pub error_measure: ErrorMeasure,
    /// Compute `sigma_min` exactly (symmetric eigen-decomposition of `J J^T`, ~1 us) at every
    /// sample instead of the warm-started inverse-iteration estimate. Default false.
    pub exact_min_singular_value: bool,
}

fn ser_measure<S: serde::Serializer>(
    m: &ErrorMeasure,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(m.name())
}

fn ser_rule<S: serde::Serializer>(r: &StepRuleKind, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(r.name())
}

impl Default for Params {
    fn default() -> Self {
        Params {
            rule: StepRuleKind::Wdls,
            w0: 0.01,
            w0_basis: W0Basis::Absolute,
            mu0: 0.1,
            gain: 1.0,
            position_tolerance_m: 1e-5,
            rotation_tolerance_rad: 1e-4,
            max_iterations: 50,
            max_iterations_far: 2000,
            step_length_m: 1e-3,
            step_angle_rad: 0.5_f64.to_radians(),
            joint_move_step_rad: 0.5_f64.to_radians(),
            max_deviation_position_m: 1e-3,
            max_deviation_rotation_rad: 1.0_f64.to_radians(),
            max_joint_step_rad: 0.05,
            wrist_flip_angle_rad: WRIST_FLIP_ANGLE_RAD,
            wrist_flip_travel_m: WRIST_FLIP_TRAVEL_M,
            approach_length_tolerance_m: 1e-4,
            approach_angle_tolerance_rad: 1e-3,
            error_measure: ErrorMeasure::Geometric,
            exact_min_singular_value: false,
        }
    }
}

fn positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PathError::InvalidParameter {
            name,
            reason: format!("must be positive and finite, got {value}"),
        })
    }
}

/// Rejects a step below its floor, stating both in the user's unit (`per_si` user units per
/// SI unit).
fn at_least(name: &'static str, value: f64, floor: f64, per_si: f64, unit: &str) -> Result<()> {
    if !(value.is_finite() && value >= floor) {
        return Err(PathError::InvalidParameter {
            name,
            reason: format!(
                "the interpolation step must be at least {} {unit}, got {} {unit}",
                floor * per_si,
                value * per_si
            ),
        });
    }
    Ok(())
}

impl Params {
    /// Checks every parameter.
    ///
    /// # Errors
    /// [`PathError::InvalidParameter`] naming the first parameter out of its domain.
    pub fn validate(&self) -> Result<()> {
        positive("w0", self.w0)?;
        positive("mu0", self.mu0)?;
        positive("gain", self.gain)?;
        if self.gain >= 2.0 {
            return Err(PathError::InvalidParameter {
                name: "gain",
                reason: format!(
                    "must be below 2 for a stable closed loop, got {}",
                    self.gain
                ),
            });
        }
        positive("position_tolerance_m", self.position_tolerance_m)?;
        positive("rotation_tolerance_rad", self.rotation_tolerance_rad)?;
        at_least(
            "step_length_m",
            self.step_length_m,
            MIN_STEP_LENGTH_M,
            1e3,
            "mm",
        )?;
        at_least(
            "step_angle_rad",
            self.step_angle_rad,
            MIN_STEP_ANGLE_RAD,
            1.0_f64.to_degrees(),
            "deg",
        )?;
        at_least(
            "joint_move_step_rad",
            self.joint_move_step_rad,
            MIN_STEP_ANGLE_RAD,
            1.0_f64.to_degrees(),
            "deg",
        )?;
        positive("max_deviation_position_m", self.max_deviation_position_m)?;
        positive(
            "max_deviation_rotation_rad",
            self.max_deviation_rotation_rad,
        )?;
        positive("max_joint_step_rad", self.max_joint_step_rad)?;
        positive("wrist_flip_angle_rad", self.wrist_flip_angle_rad)?;
        positive("wrist_flip_travel_m", self.wrist_flip_travel_m)?;
        positive(
            "approach_length_tolerance_m",
            self.approach_length_tolerance_m,
        )?;
        positive(
            "approach_angle_tolerance_rad",
            self.approach_angle_tolerance_rad,
        )?;
        for (name, v) in [
            ("max_iterations", self.max_iterations),
            ("max_iterations_far", self.max_iterations_far),
        ] {
            if v == 0 {
                return Err(PathError::InvalidParameter {
                    name,
                    reason: "must be at least 1".into(),
                });
            }
        }
        Ok(())
    }

    /// These parameters with `W0` relative to `robot`: [`W0_FRACTION_OF_MEDIAN`] of its
    /// median manipulability ([`Robot::reference_manipulability`]), and
    /// [`Params::w0_basis`] saying so. A robot whose median is not positive (fewer than six
    /// joints on a full-pose task, a degenerate chain) keeps the absolute `w0`.
    pub fn with_w0_relative_to(mut self, robot: &Robot) -> Params {
        let r = robot.reference_manipulability();
        let w0 = W0_FRACTION_OF_MEDIAN * r.median_w;
        if w0.is_finite() && w0 > 0.0 {
            self.w0 = w0;
            self.w0_basis = W0Basis::RelativeToRobot {
                median_w: r.median_w,
                fraction: W0_FRACTION_OF_MEDIAN,
                samples: r.samples,
            };
        }
        self
    }

    /// The eq 3.17 damping rule with these `W0` and `mu0`.
    pub fn damping(&self) -> Damping {
        Damping::Manipulability {
            w0: self.w0,
            mu0: self.mu0,
        }
    }

    /// The step rule [`Params::rule`] names, with eq 3.17 damping from these `w0` and `mu0`
    /// for the rules that use it: the one place the rule is built, so the damping and the
    /// verdict's `W0` are always the same number. The default `wdls` is
    /// `dq = J^T (J J^T + mu^2 I)^-1 K e`, `mu^2 = mu0^2 (1 - W/W0)^2` for `W < W0`.
    pub fn step_rule(&self) -> ParamsRule {
        match self.rule {
            StepRuleKind::Wdls => ParamsRule::Wdls(WeightedDls::new(
                TaskWeights::Identity,
                None,
                self.damping(),
            )),
            kind => ParamsRule::Boxed(kind.rule_with_manipulability(self.w0, self.mu0)),
        }
    }
}

/// The step rule of a [`Params`] ([`Params::step_rule`]): the default weighted DLS as its
/// concrete type, so that the follower's per-sample loop calls it without dynamic dispatch,
/// and every other rule boxed. It is a [`StepRule`] itself (delegating to the rule inside).
// One per followed path, on the stack: boxing the weighted DLS would add an allocation to save
// 650 bytes.
#[allow(clippy::large_enum_variant)]
pub enum ParamsRule {
    /// `wdls` with identity weights and eq 3.17 damping.
    Wdls(WeightedDls),
    /// Any other rule of [`StepRuleKind`].
    Boxed(Box<dyn StepRule + Send + Sync>),
}

impl ParamsRule {
    /// The rule as a trait object.
    pub fn as_dyn(&self) -> &(dyn StepRule + Send + Sync) {
        match self {
            ParamsRule::Wdls(r) => r,
            ParamsRule::Boxed(r) => r.as_ref(),
        }
    }
}

impl std::fmt::Debug for ParamsRule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamsRule::Wdls(r) => f.debug_tuple("Wdls").field(r).finish(),
            ParamsRule::Boxed(r) => f.debug_tuple("Boxed").field(&r.name()).finish(),
        }
    }
}

impl StepRule for ParamsRule {
    fn name(&self) -> &'static str {
        self.as_dyn().name()
    }

    fn check(&self, n_joints: usize) -> robocal_ik::Result<()> {
        self.as_dyn().check(n_joints)
    }

    fn step(
        &self,
        jacobian: &Matrix6xX<f64>,
        error: &Vector6<f64>,
        dq: &mut [f64],
    ) -> robocal_ik::Result<StepInfo> {
        self.as_dyn().step(jacobian, error, dq)
    }

    fn step_prefactored(
        &self,
        jacobian: &Matrix6xX<f64>,
        error: &Vector6<f64>,
        dq: &mut [f64],
        jjt: &JjtFactor,
    ) -> robocal_ik::Result<StepInfo> {
        self.as_dyn().step_prefactored(jacobian, error, dq, jjt)
    }
}

/// Runs `$body` with `$rule` bound to the step rule of `$params` ([`Params::step_rule`]): the
/// kind is matched once, and `$body` is compiled for the concrete weighted DLS (no dynamic
/// dispatch on the default path) and for the boxed rule.
macro_rules! with_step_rule {
    ($params:expr, |$rule:ident| $body:expr) => {
        match $params.step_rule() {
            $crate::params::ParamsRule::Wdls(r) => {
                let $rule = &r;
                $body
            }
            $crate::params::ParamsRule::Boxed(r) => {
                let $rule = r.as_ref();
                $body
            }
        }
    };
}
pub(crate) use with_step_rule;
