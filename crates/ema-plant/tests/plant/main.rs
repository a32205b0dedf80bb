//! Tests of the plant's physics, open loop: the bridges are driven directly
//! with averaged duties or switching patterns generated here.

mod common;
mod config;
mod energy;
mod faults;
mod no_load_and_stall;
mod sensors;
