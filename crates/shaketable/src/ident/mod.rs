//! System identification: ARX models (eq 20), recursive least squares (eqs 21-23), batch least squares.
