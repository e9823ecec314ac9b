//! `manipulability`: the Yoshikawa index of the Indy 7 at the two configurations of Fig 3.3.

use robocal_kinematics::builtin;

use crate::context::Context;
use crate::report::{Quantity, Row, Scenario};

/// Scenario id.
pub const ID: &str = "manipulability";

/// Runs the scenario.
///
/// # Errors
/// A missing or malformed fixture.
pub fn run(ctx: &Context) -> anyhow::Result<Scenario> {
    let robot = builtin("indy7")?;
    let table = ctx.table("fig_3_3_manipulability")?;
    let joints = table.numbered_si(["q1", "q2", "q3", "q4", "q5", "q6"])?;
    let mut rows = Vec::new();
    for (i, (n, q)) in joints.iter().enumerate() {
        let printed = table.printed(i, "w")?;
        let w_thesis = table.number(i, "w")?;
        let w = robot.yoshikawa(q)?;
        rows.push(Row::against_printed(
            *n,
            Quantity::Manipulability,
            (w - w_thesis).abs(),
            printed,
        )?);
    }
    Ok(Scenario::from_rows(
        ID,
        "Fig 3.3",
        "W = sqrt(det(J J^T)), SI, full 6x6 geometric Jacobian at the flange.",
        rows,
    ))
}
