//! URDF models, read with `urdf-rs`: the serial chain between a base link and a tip link.
//!
//! Fixed joints are folded into the next transform; `continuous` joints are unlimited
//! revolute joints. Mimic joints on the chain, closed loops (a link with two parents),
//! floating/planar/spherical joints on the chain and an ambiguous default tip are errors.

use std::collections::HashMap;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::{KinematicsError, Result};
use crate::model::{ChainJoint, JointKind, JointLimits, ModelSource, Robot};
use crate::pose::pose_from_xyzrpy;

fn origin(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    pose_from_xyzrpy([
        pose.xyz[0],
        pose.xyz[1],
        pose.xyz[2],
        pose.rpy[0],
        pose.rpy[1],
        pose.rpy[2],
    ])
}

/// Parses a URDF document and builds the chain from `base_link` to `tip_link`; `None` takes
/// the root link and the only leaf link.
///
/// # Errors
/// [`KinematicsError::Parse`] for malformed XML, [`KinematicsError::UnknownLink`],
/// [`KinematicsError::UnsupportedChain`] for branches, loops, mimic or unsupported joints.
pub fn robot_from_urdf_str(
    text: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<Robot> {
    let urdf = urdf_rs::read_from_string(text).map_err(|e| KinematicsError::Parse {
        path: None,
        line: None,
        message: format!("URDF: {e}"),
    })?;
    robot_from_urdf(&urdf, base_link, tip_link)
}

/// Builds the chain from an already parsed URDF (see [`robot_from_urdf_str`]).
///
/// # Errors
/// As [`robot_from_urdf_str`].
pub fn robot_from_urdf(
    urdf: &urdf_rs::Robot,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<Robot> {
    let links: Vec<&str> = urdf.links.iter().map(|l| l.name.as_str()).collect();
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for joint in &urdf.joints {
        for end in [&joint.parent.link, &joint.child.link] {
            if !links.contains(&end.as_str()) {
                return Err(KinematicsError::UnknownLink { name: end.clone() });
            }
        }
        if let Some(previous) = parent_joint.insert(joint.child.link.as_str(), joint) {
            return Err(KinematicsError::UnsupportedChain {
                base: joint.parent.link.clone(),
                tip: joint.child.link.clone(),
                reason: format!(
                    "link '{}' has two parent joints ('{}' and '{}'): closed loops are not supported",
                    joint.child.link, previous.name, joint.name
                ),
            });
        }
    }
    let roots: Vec<&str> = links
        .iter()
        .copied()
        .filter(|l| !parent_joint.contains_key(l))
        .collect();
    let leaves: Vec<&str> = links
        .iter()
        .copied()
        .filter(|l| !urdf.joints.iter().any(|j| j.parent.link == *l))
        .collect();
    let base = match base_link {
        Some(b) => {
            if !links.contains(&b) {
                return Err(KinematicsError::UnknownLink {
                    name: b.to_string(),
                });
            }
            b
        }
        None => match roots.as_slice() {
            [only] => only,
            _ => {
                return Err(KinematicsError::InvalidModel {
                    field: "URDF".into(),
                    reason: format!(
                        "expected one root link, found {}: {}",
                        roots.len(),
                        roots.join(", ")
                    ),
                });
            }
        },
    };
    let tip = match tip_link {
        Some(t) => {
            if !links.contains(&t) {
                return Err(KinematicsError::UnknownLink {
                    name: t.to_string(),
                });
            }
            t
        }
        None => match leaves.as_slice() {
            [only] => only,
            _ => {
                return Err(KinematicsError::UnsupportedChain {
                    base: base.to_string(),
                    tip: "?".into(),
                    reason: format!(
                        "the tree branches into {} leaf links ({}); name the tip link",
                        leaves.len(),
                        leaves.join(", ")
                    ),
                });
            }
        },
    };
    let chain_error = |reason: String| KinematicsError::UnsupportedChain {
        base: base.to_string(),
        tip: tip.to_string(),
        reason,
    };

    // Walk from the tip up to the base.
    let mut path = Vec::new();
    let mut link = tip;
    while link != base {
        let joint = parent_joint
            .get(link)
            .ok_or_else(|| chain_error(format!("'{base}' is not an ancestor of '{tip}'")))?;
        path.push(*joint);
        link = joint.parent.link.as_str();
    }
    path.reverse();

    let mut joints: Vec<ChainJoint> = Vec::new();
    let mut pending = Isometry3::identity();
    for joint in path {
        let kind = match joint.joint_type {
            urdf_rs::JointType::Fixed => {
                pending *= origin(&joint.origin);
                continue;
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(chain_error(format!(
                    "joint '{}' has unsupported type {other:?}",
                    joint.name
                )));
            }
        };
        if joint.mimic.is_some() {
            return Err(chain_error(format!(
                "joint '{}' is a mimic joint, which is not supported",
                joint.name
            )));
        }
        let axis = Vector3::new(joint.axis.xyz[0], joint.axis.xyz[1], joint.axis.xyz[2]);
        let axis = Unit::try_new(axis, 1e-12)
            .ok_or_else(|| chain_error(format!("joint '{}' has a zero axis", joint.name)))?;
        // Rotate the joint frame so that its z axis is the URDF axis; undo it afterwards.
        let align = UnitQuaternion::rotation_between_axis(&Vector3::z_axis(), &axis)
            .unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
        let align = Isometry3::from_parts(Translation3::identity(), align);
        let limits = if joint.joint_type == urdf_rs::JointType::Continuous {
            JointLimits::UNLIMITED
        } else {
            let v = joint.limit.velocity;
            JointLimits {
                lower: joint.limit.lower,
                upper: joint.limit.upper,
                velocity: (v.is_finite() && v > 0.0).then_some(v),
            }
        };
        joints.push(ChainJoint {
            name: joint.name.clone(),
            kind,
            offset: 0.0,
            limits,
            before: pending * origin(&joint.origin) * align,
            after: align.inverse(),
        });
        pending = Isometry3::identity();
    }
    match joints.last_mut() {
        Some(last) => last.after *= pending,
        None => return Err(chain_error("no movable joint between the links".into())),
    }
    let name = if urdf.name.is_empty() {
        "urdf".to_string()
    } else {
        urdf.name.clone()
    };
    Robot::build(
        name,
        ModelSource::Urdf {
            base_link: base.to_string(),
            tip_link: tip.to_string(),
        },
        joints,
    )
}
