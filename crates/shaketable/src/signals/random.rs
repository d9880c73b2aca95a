//! Band-limited random signals: seeded, flat between f1 and f2, scaled to a peak amplitude.
