//! Commission the default dual table and play the paper's tracking comparisons (Table 6,
//! Fig. 24): `cargo run --release -p shaketable --features examples --example commission_tracking [sine|random|both]`.

use shaketable::control::base::BaseLoopParams;
use shaketable::control::dof_state::DofState;
use shaketable::control::sync::SyncParams;
use shaketable::experiment::commission::{CommissionParams, CommissionTarget, commission, verify};
use shaketable::experiment::params_file::ControllerParamsFile;
use shaketable::experiment::reference::{assemble, signal_trajectory};
use shaketable::experiment::rig::SimulatedRig;
use shaketable::experiment::scenario::SignalSpec;
use shaketable::plant::PlantParams;
use shaketable::types::{Dof, N_DOF};

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "both".into());
    let args: Vec<String> = std::env::args().collect();
    let mut plant = PlantParams::default();
    if args.iter().any(|a| a == "ideal") {
        plant = plant.ideal();
    }
    if args.iter().any(|a| a == "nospec") {
        plant.specimens.clear();
    }
    if args.iter().any(|a| a == "idealsensors") {
        plant.sensors = shaketable::plant::sensors::SensorParams::ideal();
    }
    if args.iter().any(|a| a == "nospreads") {
        plant.spreads = shaketable::plant::spreads::SpreadParams::none();
    }
    let dt = plant.period;
    let base = vec![BaseLoopParams::paper_defaults(dt); plant.num_tables];
    let target = CommissionTarget {
        rig: &SimulatedRig::new(plant.clone()).unwrap(),
        base: &base,
        sync: if args.iter().any(|a| a == "nosync") {
            None
        } else {
            Some(SyncParams::paper_asmc())
        },
        sync_source: "Table 4".into(),
    };
    let mut params = CommissionParams::paper();
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = env("NA") {
        params.orders.na = v as usize;
    }
    if let Some(v) = env("NB") {
        params.orders.nb = v as usize;
    }
    if let Some(v) = env("DUR") {
        params.excitation.duration_s = v;
    }
    if let Some(v) = env("F2") {
        params.excitation.f2_hz = v;
    }
    if let Some(v) = env("PF") {
        params.prefilter_hz = if v > 0.0 { Some(v) } else { None };
    }
    if let Some(v) = env("FQ") {
        params.f_q_hz = v;
    }
    let mut file = ControllerParamsFile::default();
    let t0 = std::time::Instant::now();
    let (report, _) = commission(&target, &params, &mut file, None).unwrap();
    eprintln!("commission {:?}", t0.elapsed());
    for m in &report.models {
        eprintln!(
            "table {} {}: rls fit {:.2} % batch fit {:.2} %, p = {}, dc {:.4}, frf err {:.3} / {:.2} deg, zeros {:?}\n  poles {:?}",
            m.table,
            m.dof.name(),
            m.rls.fit_percent,
            m.batch.fit_percent,
            m.unstable_count,
            m.rls.dc_gain,
            m.frf_max_relative_error,
            m.frf_max_phase_error_deg,
            m.rls.zeros,
            m.rls.poles
        );
        for p in m.frf.iter().filter(|p| {
            [1.0, 5.0, 10.0, 20.0, 30.0, 50.0]
                .iter()
                .any(|f| (p.f_hz - f).abs() < 0.5)
        }) {
            eprintln!(
                "   {:6.2} Hz meas {:.4} {:7.2}  model {:.4} {:7.2} coh {:.3}",
                p.f_hz, p.measured_mag, p.measured_phase_deg, p.model_mag, p.model_phase_deg, p.coherence
            );
        }
    }
    let models = file.model_table(plant.num_tables, plant.period).unwrap();
    let mut tracked = [false; N_DOF];
    tracked[Dof::Z.index()] = true;
    let observer = params.observer(dt).unwrap();
    let cases: Vec<(&str, SignalSpec, f64)> = vec![
        (
            "sine 20 Hz 1.5 mm",
            SignalSpec::Sine {
                amplitude: 1.5,
                freq_hz: 20.0,
                phase_deg: 0.0,
                fade_s: 0.5,
            },
            3.0,
        ),
        (
            "random 1 mm 0.1-30 Hz",
            SignalSpec::Random {
                peak: 1.0,
                f1_hz: 0.1,
                f2_hz: 30.0,
                seed: Some(7),
                fade_s: 0.5,
            },
            10.0,
        ),
    ];
    for (name, spec, dur) in cases {
        if which != "both" && !name.starts_with(&which) {
            continue;
        }
        let n = (dur / dt) as usize;
        let traj = signal_trajectory(Dof::Z, &spec, n, dt, 1, None).unwrap();
        let reference: Vec<DofState> = assemble(n, &[(Dof::Z, traj)]);
        let skip = (1.0 / dt) as usize;
        let res = verify(&target, &models, tracked, observer, &reference.into(), skip).unwrap();
        eprintln!("{name}");
        for v in &res {
            eprintln!(
                "  {:22} rms {:.4} / {:.4} mm   max {:.4} / {:.4} mm  sync rms {:.4}",
                v.name,
                v.metrics.tracking[0].rms.z * 1e3,
                v.metrics.tracking[1].rms.z * 1e3,
                v.metrics.tracking[0].max.z * 1e3,
                v.metrics.tracking[1].max.z * 1e3,
                v.metrics.sync.rms.z * 1e3
            );
        }
    }
}
