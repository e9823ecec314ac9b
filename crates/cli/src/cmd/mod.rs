//! One module per subcommand.

pub(crate) mod calibrate;
pub(crate) mod cellargs;
pub(crate) mod check;
pub(crate) mod compose;
pub(crate) mod fk;
pub(crate) mod ik;
pub(crate) mod manip;
pub(crate) mod program;
pub(crate) mod regenerate;
pub(crate) mod register;
pub(crate) mod tcp;
pub(crate) mod transform;
pub(crate) mod tune;
