//! The `reachline` command line: subcommands over the reachline crates.
//!
//! Each subcommand is a `run` function over readers and writers, so tests
//! drive it without a process; [`cli::main`] parses arguments, opens files
//! and turns errors into one message on stderr and a non-zero exit.
#![allow(non_snake_case)] // monogram names (X_BC, p_C) are the point

pub mod cli;
pub mod commands;
mod csv_rows;
pub mod run_duration;
pub mod worked_examples;
