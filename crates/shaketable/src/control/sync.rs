//! Cross-coupled synchronization control: SMC (eq 17) and ASMC (eqs 18-19) on the sliding surface of eq 16.
