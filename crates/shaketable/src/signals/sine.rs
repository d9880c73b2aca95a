//! Sine references with optional fade-in/fade-out.
