//! Project chores: `cargo xtask reproduce-thesis`.
fn main() {}
