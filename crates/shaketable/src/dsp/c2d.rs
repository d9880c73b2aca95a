//! Continuous-to-discrete conversion: Tustin (optional pre-warp) and zero-order hold.
