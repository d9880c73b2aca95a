//! Paper Tables 2-3 (section 4.2) on the simulated dual-table plant: the three phases (no
//! IFS/GBC, IFS only, IFS + GBC) at rest and under a +-1 mm random z excitation, with the plant's
//! default valve null biases and D/A offsets. The paper's source numbers are its Tables 2-3; the
//! test checks the direction of every change phase by phase (our magnitudes are printed and
//! tabulated in docs/base-results.md). The plant starts with the balance chambers at the
//! accumulator pre-charge (the physical start), so with GBC the balance valves first charge the
//! group (time constant ~3 s): each phase is measured over 3 s after [`SETTLE_SAMPLES`] of
//! start-up (the scenarios in `examples/paper-ifs-gbc-*.toml` measure 30 s after 15 s).
use shaketable::control::base::BaseLoopParams;
use shaketable::control::base_design::BaseDesign;
use shaketable::control::closed_loop::{ClosedLoop, ClosedLoopSetup, TrackingSetup};
use shaketable::control::dof_state::DofState;
use shaketable::experiment::metrics::ForceMaxima;
use shaketable::experiment::runner::run;
use shaketable::plant::{MultiTablePlant, PlantParams};
use shaketable::signals::random::BandLimitedRandom;
use shaketable::types::DofVec;

/// Start-up left out of the maxima: 12 s at 1 ms (four GBC charging time constants).
const SETTLE_SAMPLES: usize = 12_000;
/// Samples per phase: start-up + 3 s measured.
const PHASE_SAMPLES: usize = SETTLE_SAMPLES + 3_000;

/// Force maxima over both tables of one phase (`ifs`, `gbc`) on a fresh plant, after the
/// start-up.
fn phase(reference: &[DofState], ifs: bool, gbc: bool) -> ForceMaxima {
    let params = PlantParams::default();
    let mut plant = MultiTablePlant::try_new(params.clone()).unwrap();
    let base = (0..params.num_tables)
        .map(|t| {
            let mut b =
                BaseLoopParams::designed(&plant.describe_table(t).unwrap(), &BaseDesign::default()).unwrap();
            b.ifs_enabled = ifs;
            b.gbc_enabled = gbc;
            b
        })
        .collect();
    let setup = ClosedLoopSetup {
        base,
        sync: None,
        tracking: TrackingSetup::default(),
        period_s: params.period,
    };
    let mut ctl = ClosedLoop::try_new(&setup, reference.to_vec()).unwrap();
    let (_, metrics) = run(&mut plant, &mut ctl, None, SETTLE_SAMPLES, &mut |_| {}).unwrap();
    metrics.forces
}

fn three_phases(reference: &[DofState]) -> [ForceMaxima; 3] {
    let p = [
        phase(reference, false, false),
        phase(reference, true, false),
        phase(reference, true, true),
    ];
    for (name, f) in ["no IFS/GBC", "IFS", "IFS+GBC"].iter().zip(&p) {
        println!(
            "{name:>10}: horizontal output {:8.0} N inner {:8.0} N | vertical output {:8.0} N inner {:8.0} N",
            f.horizontal_output_max_n,
            f.horizontal_inner_max_n,
            f.vertical_output_max_n,
            f.vertical_inner_max_n
        );
    }
    p
}

fn check_paper_ordering(p: &[ForceMaxima; 3]) {
    // Paper Tables 2-3: IFS cuts every inner force and the horizontal output by an order of
    // magnitude; GBC then cuts the vertical output.
    assert!(
        p[1].horizontal_inner_max_n < 0.2 * p[0].horizontal_inner_max_n,
        "{p:?}"
    );
    assert!(
        p[1].vertical_inner_max_n < 0.2 * p[0].vertical_inner_max_n,
        "{p:?}"
    );
    assert!(
        p[1].horizontal_output_max_n < 0.5 * p[0].horizontal_output_max_n,
        "{p:?}"
    );
    assert!(p[1].vertical_output_max_n < p[0].vertical_output_max_n, "{p:?}");
    // GBC: without it the balance chambers stay at the accumulator pre-charge (9.2 kN each of
    // the ~20 kN per corner) and the vertical cylinders carry the rest; GBC charges them to the
    // static load, leaving the vertical cylinders the uneven share (paper: 1.4e4 -> 1.2e3 N at
    // rest, 1.4e4 -> 3e3 N random). Measured (docs/base-results.md): 13.7 kN -> 2.8 kN at rest.
    assert!(
        p[2].vertical_output_max_n < 0.7 * p[1].vertical_output_max_n,
        "{p:?}"
    );
    // GBC acts on the vertical balance only: the inner forces stay IFS's.
    assert!(
        p[2].horizontal_inner_max_n < 1.5 * p[1].horizontal_inner_max_n,
        "{p:?}"
    );
}

#[test]
fn table_2_at_rest_ifs_then_gbc_cut_the_forces() {
    let reference = vec![DofState::default(); PHASE_SAMPLES];
    let p = three_phases(&reference);
    check_paper_ordering(&p);
    // At rest the horizontal cylinders must not ring with IFS on (paper: 2.8e4 -> 500 N). The
    // 40 Hz acceleration-crossover cap keeps the yaw loop from limit-cycling at 104 Hz (measured:
    // 53 kN of horizontal output without the cap, 6.4 kN with it but without the feedback zero
    // and integral; docs/base-results.md): what remains is static, the two tables pushing
    // against each other through the stiff specimen.
    assert!(
        p[1].horizontal_output_max_n < 0.15 * p[0].horizontal_output_max_n,
        "{p:?}"
    );
    assert!(p[1].horizontal_inner_max_n < 1000.0, "{p:?}");
}

#[test]
fn table_3_random_ifs_then_gbc_cut_the_forces() {
    let z = BandLimitedRandom {
        f1: 0.1,
        f2: 30.0,
        peak: 1e-3,
        seed: 3,
        fade_s: 0.3,
    }
    .samples(PHASE_SAMPLES, 1e-3)
    .unwrap();
    let reference: Vec<DofState> = z
        .iter()
        .map(|v| DofState::at_rest(DofVec::from_row_slice(&[0.0, 0.0, *v, 0.0, 0.0, 0.0])))
        .collect();
    check_paper_ordering(&three_phases(&reference));
}
