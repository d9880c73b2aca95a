//! Oil, servo valve and cylinder chamber physics.
