//! Safety interlocks: limits, sensor faults, link faults; gradual synchronized shutdown.
