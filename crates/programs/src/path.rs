//! A program's motions as a path in the robot base frame, the neutral CSV export, and the arc
//! geometry of circular motions.
//!
//! [`base_path`] resolves every motion to a [`PathMotion`]: the TCP pose in the robot base
//! frame (`F * target` for a target in frame `F`; `F` from the program's declaration or the
//! caller's `frames`), the joint values of a joint target (and its pose by FK when a robot is
//! given), the via point of a circular motion, and the source line. A feasibility check samples
//! linear motions on the line, joint motions in joint space, circular motions on the arc
//! ([`Arc`]). [`base_path`] keeps file order; [`in_execution_order`] puts the motions in the
//! order the program runs them where the reader follows procedure calls (what the program
//! check follows), leaving out the motions the entry routine never reaches.
//!
//! [`to_csv`] writes the path CSV that `check`/`regenerate` read: a `#` header line stating the
//! frame (robot base) and units, then `x_mm,y_mm,z_mm,u_deg,v_deg,w_deg,move,tag,speed_mm_s`
//! (`R = Rz(w) Ry(v) Rx(u)`). A circular motion is exported as its arc sampled every
//! `arc_step_m` (linear moves, the samples tagged `via`, the end point untagged); a joint target
//! needs the robot for its pose. Not carried over: configuration data, approximation
//! (blending) settings, accelerations, I/O and everything else that is not a motion.

use std::collections::HashMap;

use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};
use robocal_kinematics::Robot;
use robocal_kinematics::pose::xyzrpy_from_pose;

use crate::correct::Note;
use crate::error::{ProgramError, Result};
use crate::model::{FrameRef, JointTarget, Motion, MoveKind, Program, Target};

/// Most samples one arc is cut into.
pub const MAX_ARC_SAMPLES: usize = 100_000;

/// One motion resolved into the robot base frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PathMotion {
    /// Joint, linear or circular.
    pub kind: MoveKind,
    /// TCP pose in the robot base frame (`None` for a joint target without a robot).
    pub pose: Option<Isometry3<f64>>,
    /// Joint values of a joint target as the program states them (the controller's values,
    /// rad or m); its `pose` comes from them mapped by [`Robot::model_from_controller`].
    pub joints: Option<Vec<f64>>,
    /// The same joint target in the robot model's convention (a robot given), as commanded:
    /// possibly outside the joint limits. A check reaches the target at these joints (the
    /// program's branch) rather than solving IK for its pose; see [`joint_target_problem`].
    pub model_joints: Option<Vec<f64>>,
    /// The via point of a circular motion, robot base frame.
    pub via: Option<Isometry3<f64>>,
    /// Programmed TCP speed, m/s.
    pub speed_m_s: Option<f64>,
    /// File name as given.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// Index of the motion in [`Program::motions`].
    pub motion: usize,
}

/// A circular arc through start, via and end (positions), with the orientation interpolated
/// from start to end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// Centre, m.
    pub center: Point3<f64>,
    /// Radius, m.
    pub radius: f64,
    /// Unit normal; the arc turns positively about it from start to end.
    pub normal: Unit<Vector3<f64>>,
    /// Angle swept from start to end, rad, in `(0, 2 pi)`.
    pub sweep: f64,
    /// Angle from start to the via point, rad.
    pub via_angle: f64,
    start: Isometry3<f64>,
    end_rotation: UnitQuaternion<f64>,
}

impl Arc {
    /// The arc from `start` through `via` to `end`; `None` when the three positions are
    /// (nearly) collinear or coincide.
    pub fn through(
        start: &Isometry3<f64>,
        via: &Isometry3<f64>,
        end: &Isometry3<f64>,
    ) -> Option<Arc> {
        let p0 = start.translation.vector;
        let u = via.translation.vector - p0;
        let v = end.translation.vector - p0;
        let w = u.cross(&v);
        let w2 = w.norm_squared();
        let scale = u.norm_squared().max(v.norm_squared());
        if w2.is_nan() || w2 <= 1e-18 * scale * scale || !w2.is_finite() {
            return None;
        }
        let offset = (v * u.norm_squared() - u * v.norm_squared()).cross(&w) / (2.0 * w2);
        let center = p0 + offset;
        let normal = Unit::new_normalize(w);
        let r0 = p0 - center;
        let angle_of = |p: Vector3<f64>| {
            let r = p - center;
            let a = r0.cross(&r).dot(&normal).atan2(r0.dot(&r));
            if a <= 0.0 {
                a + 2.0 * std::f64::consts::PI
            } else {
                a
            }
        };
        Some(Arc {
            center: Point3::from(center),
            radius: r0.norm(),
            normal,
            sweep: angle_of(end.translation.vector),
            via_angle: angle_of(via.translation.vector),
            start: *start,
            end_rotation: end.rotation,
        })
    }

    /// Arc length, m.
    pub fn length(&self) -> f64 {
        self.radius * self.sweep
    }

    /// The pose at fraction `s` in `[0, 1]` of the arc (position on the circle, orientation
    /// slerped from start to end).
    pub fn at(&self, s: f64) -> Isometry3<f64> {
        let rot = UnitQuaternion::from_axis_angle(&self.normal, self.sweep * s);
        let p = self.center.coords + rot * (self.start.translation.vector - self.center.coords);
        let q = self.start.rotation.slerp(&self.end_rotation, s);
        Isometry3::from_parts(p.into(), q)
    }

    /// Number of equal pieces for samples at most `step_m` apart (at least 1).
    ///
    /// # Errors
    /// A step that is not positive, or more than [`MAX_ARC_SAMPLES`] pieces.
    pub fn pieces(&self, step_m: f64) -> std::result::Result<usize, String> {
        if step_m.is_nan() || step_m <= 0.0 {
            return Err(format!("arc step must be positive, got {step_m} m"));
        }
        let n = (self.length() / step_m).ceil();
        if n.is_nan() || n > MAX_ARC_SAMPLES as f64 {
            return Err(format!(
                "arc of {:.3} mm needs more than {MAX_ARC_SAMPLES} samples at {:.3} mm",
                self.length() * 1000.0,
                step_m * 1000.0
            ));
        }
        Ok((n as usize).max(1))
    }
}

fn frame_pose(
    program: &Program,
    frames: &HashMap<String, Isometry3<f64>>,
    f: &Option<FrameRef>,
    file: &str,
    line: usize,
) -> Result<Isometry3<f64>> {
    let Some(f) = f else {
        return Ok(Isometry3::identity());
    };
    if let Some(d) = f.decl.and_then(|i| program.frames.get(i)) {
        return Ok(d.pose);
    }
    frames.get(&f.name).copied().ok_or_else(|| ProgramError::Correction {
        at: crate::error::Location { file: file.to_string(), line, column: 1 },
        reason: format!("the target is in frame '{}', which the program does not define; give it with --frame {}=frame.json", f.name, f.name),
    })
}

/// A target's pose in the robot base frame and its joints (joint targets: the controller's
/// and the model's values).
type Resolved = (Option<Isometry3<f64>>, Option<Vec<f64>>, Option<Vec<f64>>);

/// [`Robot::model_from_controller`] without its finiteness check (a value that is not finite
/// stays so): `q_model[i] = sign * q[i] + offset + factor * q[j]`.
fn model_from_controller_lenient(robot: &Robot, q: &[f64]) -> Vec<f64> {
    robot
        .controller_map()
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let coupled = m.coupling.map_or(0.0, |(j, f)| f * q[j]);
            m.sign * q[i] + m.offset + coupled
        })
        .collect()
}

/// Why a joint target (robot model convention, SI) cannot be commanded, in the user's words:
/// a value that is not finite, beyond any position (`robocal_pathregen`'s bound of 1e4), or
/// outside the joint's limits (naming the joint, the value and the limits in degrees or mm);
/// `None` when every value is allowed. The same rule the path check applies.
pub fn joint_target_problem(robot: &Robot, q_model: &[f64]) -> Option<String> {
    /// As `robocal_pathregen::MAX_COMMANDED_JOINT` (this crate does not depend on it).
    const MAX_COMMANDED_JOINT: f64 = 1e4;
    for (i, (v, joint)) in q_model.iter().zip(robot.joints()).enumerate() {
        let (scale, unit) = match joint.kind {
            robocal_kinematics::JointKind::Revolute => (180.0 / std::f64::consts::PI, "deg"),
            robocal_kinematics::JointKind::Prismatic => (1e3, "mm"),
        };
        let name = format!("joint {} ({})", i + 1, joint.name);
        if !v.is_finite() || v.abs() > MAX_COMMANDED_JOINT {
            return Some(format!(
                "{name} = {:e} {unit} (robot model convention) is not a joint position",
                v * scale
            ));
        }
        if !joint.limits.contains(*v) {
            return Some(format!(
                "{name} = {:.3} {unit} (robot model convention) is outside its limits \
                 [{:.3}, {:.3}] {unit}",
                v * scale,
                joint.limits.lower * scale,
                joint.limits.upper * scale
            ));
        }
    }
    None
}

/// A joint target's pose in the robot base frame by FK, with its values in the controller's
/// and the model's convention (see [`Resolved`]).
fn joint_target_pose(
    program: &Program,
    m: &Motion,
    r: &Robot,
    j: &JointTarget,
) -> Result<Resolved> {
    // The program states the controller's joint values; the model's may differ in sign, zero
    // and coupling (`Robot::controller_map`).
    let n = r.n_joints();
    if j.joints.len() < n {
        return Err(ProgramError::Correction {
            at: program.motion_location(m),
            reason: format!(
                "the joint target has {} values, the robot {n} joints",
                j.joints.len()
            ),
        });
    }
    let err = |e: robocal_kinematics::KinematicsError| ProgramError::Correction {
        at: program.motion_location(m),
        reason: format!("FK of the joint target: {e}"),
    };
    // Mapped without the finiteness check: a value out of range is the check's verdict on
    // this motion, not an error of the whole program.
    let q = model_from_controller_lenient(r, &j.joints[..n]);
    // The pose of a value that is not finite is taken at zero; the motion is infeasible
    // anyway.
    let q_fk: Vec<f64> = q
        .iter()
        .map(|v| if v.is_finite() { *v } else { 0.0 })
        .collect();
    let world = r.fk(&q_fk).map_err(err)?;
    Ok((
        Some(r.base().inverse() * world),
        Some(j.joints.clone()),
        Some(q),
    ))
}

/// One target of motion `m` (its end point or via point) in the robot base frame: a
/// Cartesian target through `frame` (the motion's frame as the path takes it,
/// [`Program::checked_frame`]), a joint target by FK when a robot is given.
fn target_in_base(
    program: &Program,
    frames: &HashMap<String, Isometry3<f64>>,
    robot: Option<&Robot>,
    (m, frame): (&Motion, &Option<FrameRef>),
    file: &str,
    t: &Target,
) -> Result<Resolved> {
    match t {
        Target::Cartesian(c) => Ok((
            Some(frame_pose(program, frames, frame, file, m.line)? * c.pose),
            None,
            None,
        )),
        Target::Joints(j) => match robot {
            Some(r) => joint_target_pose(program, m, r, j),
            None => Ok((None, Some(j.joints.clone()), None)),
        },
        Target::Unknown(_) => Ok((None, None, None)),
    }
}

/// What the path says of a motion whose frame each call sets: it is checked in the frame of
/// the first call, and the other calls are not checked.
fn first_call_note(program: &Program, per_call: &crate::model::ParameterFrames) -> String {
    let (first, others) = per_call.calls.split_first().map_or_else(
        || (String::new(), String::new()),
        |(first, others)| (program.call_site(first), program.call_sites(others)),
    );
    format!(
        "the work object is a routine parameter that the calls set differently: the path takes \
         this motion in the frame of the first call ({first}); the calls with {others} are not \
         checked"
    )
}

/// Every motion with a stated target, in the robot base frame, in file order; motions to
/// targets the program does not state are left out and noted.
///
/// # Errors
/// A target in a frame neither declared nor given; FK failure for a joint target.
pub fn base_path(
    program: &Program,
    frames: &HashMap<String, Isometry3<f64>>,
    robot: Option<&Robot>,
) -> Result<(Vec<PathMotion>, Vec<Note>)> {
    let mut out = Vec::with_capacity(program.motions.len());
    let mut notes = Vec::new();
    for (motion, m) in program.motions.iter().enumerate() {
        let file = program
            .files
            .get(m.file)
            .map(|f| f.name.clone())
            .unwrap_or_default();
        if let Target::Unknown(text) = &m.target {
            notes.push(Note {
                file: file.clone(),
                line: m.line,
                message: format!("target '{text}' is not stated in the program; left out"),
            });
            continue;
        }
        let frame = program.checked_frame(motion).unwrap_or(&m.frame);
        if let Some(per_call) = program.parameter_frames_of(motion) {
            notes.push(Note {
                file: file.clone(),
                line: m.line,
                message: first_call_note(program, per_call),
            });
        }
        let (pose, joints, model_joints) =
            target_in_base(program, frames, robot, (m, frame), &file, &m.target)?;
        let via = match &m.via {
            Some(v) => target_in_base(program, frames, robot, (m, frame), &file, v)?.0,
            None => None,
        };
        out.push(PathMotion {
            kind: m.kind,
            pose,
            joints,
            model_joints,
            via,
            speed_m_s: m.speed_m_s,
            file,
            line: m.line,
            motion,
        });
    }
    Ok((out, notes))
}

/// What a check says of a motion [`in_execution_order`] leaves out.
pub const NOT_REACHED: &str = "not reached from the program's entry routine (RAPID main) \
     through the procedure calls the reader follows: not part of the checked path (a routine \
     run another way, by an interrupt, another task or a late-bound call, is not checked)";

/// The motions of a path (as [`base_path`] gives them) in the order the program runs them,
/// where the reader follows procedure calls ([`Motion::execution`], RAPID from `main`):
/// every motion the entry routine reaches, at its rank, once (a routine called more than
/// once is followed at its first call). A motion the entry routine never reaches is not
/// part of the run as read: it is left out of the path and returned apart (second), so that
/// it is not checked as if it ran between two others. Where no motion has a rank (the
/// dialect runs its file top to bottom, or no entry routine was found), the path stays in
/// file order and nothing is left out.
pub fn in_execution_order(
    program: &Program,
    motions: Vec<PathMotion>,
) -> (Vec<PathMotion>, Vec<PathMotion>) {
    let rank = |m: &PathMotion| program.motions.get(m.motion).and_then(|x| x.execution);
    if !program.motions.iter().any(|m| m.execution.is_some()) {
        return (motions, Vec::new());
    }
    let (mut reached, not_reached): (Vec<PathMotion>, Vec<PathMotion>) =
        motions.into_iter().partition(|m| rank(m).is_some());
    reached.sort_by_key(|m| rank(m));
    (reached, not_reached)
}

/// Appends one row; `Err` when a number is not finite in the CSV's units (mm, deg, mm/s),
/// which a finite pose in metres can overflow.
fn csv_row(
    out: &mut String,
    pose: &Isometry3<f64>,
    mv: &str,
    tag: &str,
    speed: Option<f64>,
) -> std::result::Result<(), String> {
    let p = xyzrpy_from_pose(pose);
    let values = [
        p[0] * 1000.0,
        p[1] * 1000.0,
        p[2] * 1000.0,
        p[3].to_degrees(),
        p[4].to_degrees(),
        p[5].to_degrees(),
    ];
    let speed_mm_s = speed.map(|s| s * 1000.0);
    if values.iter().chain(&speed_mm_s).any(|v| !v.is_finite()) {
        return Err(
            "the pose (or speed) is not a finite number in mm and deg: it is out of range".into(),
        );
    }
    let sp = speed_mm_s.map(|s| format!("{s:.3}")).unwrap_or_default();
    out.push_str(&format!(
        "{:.4},{:.4},{:.4},{:.6},{:.6},{:.6},{mv},{tag},{sp}\n",
        values[0], values[1], values[2], values[3], values[4], values[5]
    ));
    Ok(())
}

/// The path CSV of `motions` (see the module docs); `source` names the program in the header.
///
/// # Errors
/// A joint target without a pose (no robot given), a circular motion without a start or
/// whose points are collinear, too many arc samples.
pub fn to_csv(motions: &[PathMotion], source: &str, arc_step_m: f64) -> Result<String> {
    let mut out = format!(
        "# path exported from {source}; frame: robot base; units: mm, deg (R = Rz(w) Ry(v) Rx(u)), speed mm/s\n\
         x_mm,y_mm,z_mm,u_deg,v_deg,w_deg,move,tag,speed_mm_s\n"
    );
    let mut prev: Option<Isometry3<f64>> = None;
    for m in motions {
        let at = || crate::error::Location {
            file: m.file.clone(),
            line: m.line,
            column: 1,
        };
        let fail = |reason: String| ProgramError::Correction { at: at(), reason };
        let Some(pose) = m.pose else {
            return Err(ProgramError::Correction {
                at: at(),
                reason: "a joint target needs the robot (--robot) for its pose in the CSV".into(),
            });
        };
        match m.kind {
            MoveKind::Joint => csv_row(&mut out, &pose, "J", "", m.speed_m_s).map_err(fail)?,
            MoveKind::Linear => csv_row(&mut out, &pose, "L", "", m.speed_m_s).map_err(fail)?,
            MoveKind::Circular => {
                let (Some(start), Some(via)) = (prev, m.via) else {
                    return Err(ProgramError::Correction {
                        at: at(),
                        reason: "a circular motion needs a start point and a stated via point"
                            .into(),
                    });
                };
                let arc =
                    Arc::through(&start, &via, &pose).ok_or_else(|| ProgramError::Correction {
                        at: at(),
                        reason:
                            "the start, via and end points of the circular motion are collinear"
                                .into(),
                    })?;
                let n = arc
                    .pieces(arc_step_m)
                    .map_err(|reason| ProgramError::Correction { at: at(), reason })?;
                for k in 1..n {
                    csv_row(
                        &mut out,
                        &arc.at(k as f64 / n as f64),
                        "L",
                        "via",
                        m.speed_m_s,
                    )
                    .map_err(fail)?;
                }
                csv_row(&mut out, &pose, "L", "", m.speed_m_s).map_err(fail)?;
            }
        }
        prev = Some(pose);
    }
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// `main` calls `b` before `a`, `a` twice; `never` is not called.
    const CALLS: &str = "\
MODULE M
  CONST robtarget pa := [[10,0,0],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget pb := [[20,0,0],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC never()
    MoveL pb, v100, fine, tool0;
  ENDPROC
  PROC a()
    MoveL pa, v100, fine, tool0;
  ENDPROC
  PROC b()
    MoveJ pb, v100, fine, tool0;
  ENDPROC
  PROC main()
    b;
    a;
    a;
  ENDPROC
ENDMODULE
";

    fn lines(motions: &[PathMotion]) -> Vec<usize> {
        motions.iter().map(|m| m.line).collect()
    }

    #[test]
    fn the_path_in_execution_order_follows_the_calls_and_leaves_out_what_main_never_reaches() {
        let p = crate::parse_program(
            "rapid",
            vec![crate::SourceFile::new("m.mod", CALLS.as_bytes().to_vec())],
        )
        .unwrap();
        let (motions, _) = base_path(&p, &HashMap::new(), None).unwrap();
        assert_eq!(lines(&motions), [5, 8, 11]);
        let (run, left_out) = in_execution_order(&p, motions);
        assert_eq!(lines(&run), [11, 8]);
        assert_eq!(lines(&left_out), [5]);
        assert_eq!(run[0].kind, MoveKind::Joint);
        // A dialect that runs its file top to bottom keeps file order, nothing left out.
        let ur = crate::parse_program(
            "urscript",
            vec![crate::SourceFile::new(
                "j.script",
                b"def j():\n  movel(p[0.1,0,0.3,0,3.14,0])\n  movej(p[0.2,0,0.3,0,3.14,0])\nend\n"
                    .to_vec(),
            )],
        )
        .unwrap();
        let (motions, _) = base_path(&ur, &HashMap::new(), None).unwrap();
        let (run, left_out) = in_execution_order(&ur, motions);
        assert_eq!(lines(&run), [2, 3]);
        assert!(left_out.is_empty());
    }

    #[test]
    fn arc_passes_through_its_three_points_on_a_circle() {
        let p = |x: f64, y: f64, z: f64| Isometry3::translation(x, y, z);
        let (a, b, c) = (p(1.0, 0.0, 0.5), p(0.0, 1.0, 0.5), p(-1.0, 0.0, 0.5));
        let arc = Arc::through(&a, &b, &c).unwrap();
        assert!((arc.radius - 1.0).abs() < 1e-12);
        assert!((arc.sweep - std::f64::consts::PI).abs() < 1e-12);
        assert!((arc.via_angle - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        for k in 0..=10 {
            let q = arc.at(k as f64 / 10.0).translation.vector;
            assert!(((q - arc.center.coords).norm() - 1.0).abs() < 1e-12);
        }
        assert!((arc.at(0.5).translation.vector - b.translation.vector).norm() < 1e-12);
        assert!((arc.at(1.0).translation.vector - c.translation.vector).norm() < 1e-12);
        // The other way round: via on the far side gives the long arc.
        let long = Arc::through(&a, &p(0.0, -1.0, 0.5), &p(0.0, 1.0, 0.5)).unwrap();
        assert!((long.sweep - 1.5 * std::f64::consts::PI).abs() < 1e-12);
        assert!(Arc::through(&a, &p(2.0, 0.0, 0.5), &p(3.0, 0.0, 0.5)).is_none());
        assert!(arc.pieces(0.0).is_err());
        assert!(arc.pieces(1e-9).is_err());
    }
}
