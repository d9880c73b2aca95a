//! Step references with optional ramp.
