//! Analysis: error metrics, Welch H1 frequency responses, response spectra (Nigam-Jennings), THD.
