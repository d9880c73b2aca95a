//! Zero-phase-error tracking controller (ZPETC) inverse, eqs 24-31: causal (eq 25) and preview forms.
