//! Real polynomials in descending powers: multiply, evaluate, roots (companion matrix).
