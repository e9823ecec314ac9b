//! One module per subcommand.

pub mod compose;
pub mod fk;
pub mod ik;
pub mod manip;
pub mod register;
pub mod transform;
