//! The criterion benchmarks of robocal, gathered in one package outside the main workspace.
//!
//! The bench sources live beside the crates they measure (`crates/<crate>/benches/`); this
//! package only declares them, so that criterion and the comparison crates are built for
//! `cargo bench` and never for `cargo test`. Run them with
//! `cargo bench --manifest-path crates/bench/Cargo.toml --bench <name>` or `cargo xtask bench`.
