//! # shaketable-rt
//!
//! The real-time side of shaketable: a fixed-rate loop on absolute deadlines, the UDP I/O link
//! protocol between controller and table (or DAQ), and the hardware-in-the-loop plant server
//! that serves the simulated plant behind the same link.
