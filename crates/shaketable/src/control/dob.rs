//! Disturbance observer with the Q filter of eq 37, in the simplified form of Fig. 12.
