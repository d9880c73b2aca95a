//! The paper's published results, the columns every comparison prints beside ours (mm for
//! displacements and N for forces, as printed).

/// Table 2: maximum forces at rest, N, rows horizontal output, horizontal inner, vertical output,
/// vertical inner; columns without IFS, with IFS, with IFS + GBC.
pub const TABLE_2_FORCES_N: [[f64; 3]; 4] = [
    [2.8e4, 500.0, 500.0],
    [2.6e4, 200.0, 200.0],
    [4.8e4, 1.4e4, 1200.0],
    [2.7e4, 2000.0, 1000.0],
];

/// Table 3: maximum forces under random motion, N (rows and columns as [`TABLE_2_FORCES_N`]).
pub const TABLE_3_FORCES_N: [[f64; 3]; 4] = [
    [2.5e4, 3000.0, 3000.0],
    [2.3e4, 600.0, 600.0],
    [4.4e4, 1.4e4, 3000.0],
    [2.2e4, 1000.0, 1000.0],
];

/// Fig. 18: maximum sync error of the 2 mm 12 Hz sine, mm: no sync, SMC, ASMC.
pub const FIG_18_SYNC_MAX_MM: [f64; 3] = [1.301, 0.866, 0.3];

/// Table 5: maximum sync error of the +-1 mm 0.1-30 Hz random test, mm: no sync, SMC, ASMC.
pub const TABLE_5_SYNC_MAX_MM: [f64; 3] = [0.2888, 0.1994, 0.0306];
/// Table 5: RMS sync error of the same test, mm.
pub const TABLE_5_SYNC_RMS_MM: [f64; 3] = [0.0854, 0.056, 0.0089];

/// Fig. 24: maximum tracking error of the 1.5 mm 20 Hz sine, mm, per control (traditional,
/// feed-forward, feed-forward + DOB) and table (1, 2).
pub const FIG_24_TRACKING_MAX_MM: [[f64; 2]; 3] = [[2.328, 2.18], [0.7435, 0.5042], [0.3169, 0.2109]];

/// Table 6: maximum tracking error of the random test, mm (rows and columns as
/// [`FIG_24_TRACKING_MAX_MM`]).
pub const TABLE_6_TRACKING_MAX_MM: [[f64; 2]; 3] = [[0.735, 0.8015], [0.4405, 0.4848], [0.181, 0.2331]];
/// Table 6: RMS tracking error of the random test, mm.
pub const TABLE_6_TRACKING_RMS_MM: [[f64; 2]; 3] = [[0.2425, 0.2514], [0.1173, 0.1227], [0.0454, 0.05]];
