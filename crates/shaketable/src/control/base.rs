//! The base DOF loop of one table (paper Fig. 8): TVC in DOF space, H_f to actuators, IFS, GBC.
