//! Linear and logarithmic swept sines.
