//! Filter design (Butterworth) and zero-phase offline filtering.
