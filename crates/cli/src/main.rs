//! The `robocal` command-line tool.
fn main() {}
