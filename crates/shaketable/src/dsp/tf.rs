//! Discrete transfer functions in z: expanded and factored forms, frequency response, filtering.
