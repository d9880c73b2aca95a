//! Inner-force suppression: actuator forces from chamber pressures, projected with H_if, fed back.
