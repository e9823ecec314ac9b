//! The integration tests of `robocal-programs`, built as one test binary: each file of this folder is a
//! module of it. One binary links once and compiles the shared generic code once, where one
//! binary per file did both for every file. A new test file gets a `mod` line here (the tidy
//! test checks that none is left out).

mod call_frames;
mod corpus;
mod correct;
mod export;
mod fixtures;
mod inform;
mod memory;
mod properties;
mod rapid_fanuc;
mod readers;
mod verdicts;
