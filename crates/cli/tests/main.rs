//! The integration tests of `robocal-cli`, built as one test binary: each file of this folder is a
//! module of it. One binary links once and compiles the shared generic code once, where one
//! binary per file did both for every file. A new test file gets a `mod` line here (the tidy
//! test checks that none is left out).

mod common;
mod examples;
mod ik_cmd;
mod inform_cmds;
mod interrupt;
mod kinematics_cmds;
mod pathregen_cmds;
mod program_cmds;
mod registration_cmds;
mod reliability_cmds;
mod stdout;
mod tcp_cmd;
mod tool_axis_cmds;
