//! Three-variable control (displacement, velocity, acceleration) with reference generator, per DOF.
