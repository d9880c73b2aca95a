//! Integration tests of the real-time crate, in one test binary. (`no_alloc` stays a binary of
//! its own: it installs a counting global allocator.)

#[path = "../common/mod.rs"]
mod common;

mod decoder_props;
mod faults;
mod loopback;
mod session;
mod valve_bench;
