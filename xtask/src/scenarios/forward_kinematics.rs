//! `forward-kinematics`: the joint table under Table 4.3 ("Angles for the path in the real
//! work object frame") through the Indy 7 model of Fig 4.2 at the flange, against the poses
//! of Table 4.3.

use robocal_kinematics::builtin;
use robocal_kinematics::pose::{pose_from_xyzrpy, rotation_distance};

use crate::context::Context;
use crate::report::{Quantity, Row, Scenario};

/// Scenario id.
pub const ID: &str = "forward-kinematics";

/// Runs the scenario.
///
/// # Errors
/// A missing or malformed fixture, or a joint table whose rows do not match Table 4.3's.
pub fn run(ctx: &Context) -> anyhow::Result<Scenario> {
    let robot = builtin("indy7")?;
    let joints = ctx.joints_si::<6>("table_4_3_joints")?;
    let poses = ctx.poses_si("table_4_3_real_path")?;
    anyhow::ensure!(
        joints.iter().map(|j| j.0).eq(poses.iter().map(|p| p.0)),
        "table_4_3_joints and table_4_3_real_path number their rows differently"
    );
    let mut rows = Vec::new();
    for ((n, q), (_, pose)) in joints.iter().zip(&poses) {
        let flange = robot.fk_flange(q)?;
        let printed = pose_from_xyzrpy(*pose);
        let position = (flange.translation.vector - printed.translation.vector).norm();
        let orientation = rotation_distance(&flange.rotation, &printed.rotation);
        rows.push(Row::measured(*n, Quantity::Position, position)?);
        rows.push(Row::measured(*n, Quantity::Orientation, orientation)?);
    }
    Ok(Scenario::from_rows(
        ID,
        "Table 4.3",
        "FK of the Indy 7 (Fig 4.2, modified DH, flange, no tool) at each row of the joint table \
         under Table 4.3, against the Table 4.3 pose (R = Rz(w) Ry(v) Rx(u)).",
        rows,
    ))
}
