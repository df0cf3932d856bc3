//! The `agv` program's library half: every subcommand is a module of [`cmd`], so that the
//! integration tests call the same code as the command line.
#![deny(missing_docs)]

pub mod cmd;
pub mod record;
pub mod report;

/// The README's Rust examples, compiled and run as doc tests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
