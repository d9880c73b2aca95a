//! Hydraulic design of section 2: cylinders (eqs 1-3), valves (eq 4, Fig. 5), capability curve (Fig. 4), gravity balance (eqs 5-8), power supply (eqs 9-13).
