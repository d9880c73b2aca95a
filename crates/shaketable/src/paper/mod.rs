//! The paper's published values in one place (Zhang et al. 2016): Table 4's reaching gains, the
//! identified models of eqs 43-44, and the results of Tables 2, 3, 5, 6 and Figs. 18 and 24 that
//! every comparison prints beside ours. The section-2 design numbers live with the design
//! (`design::standard` and the design report), since the design reproduces them from eqs 1-13.

pub mod models;
pub mod results;
pub mod table4;
