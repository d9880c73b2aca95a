//! Gravity-balance control: a proportional force loop per balance chamber (section 2.4, Fig. 6).
