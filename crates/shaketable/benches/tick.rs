//! The FULL dual-table controller tick of Fig. 9 plus the interlock check: per table the base
//! loop (TVC, H_f, IFS, GBC), the ASMC cross-coupled sync law, on z the preview ZPETC inverse of
//! the paper's identified models (eq 43: G_d for table 1, G_d2 for table 2) behind the DOB
//! (eq 37 Q filter, f_q = 48 Hz), then `SafetySupervisor::check` on every limit.
//! `cargo bench -p shaketable --features bench --bench tick`
//!
//! Measurements come from the real plant: the plant is run under the same controller for 0.5 s
//! first and every timed tick sees one of those recorded measurements (the plant itself is not
//! timed). Criterion gives the median over batches; the per-tick median and p99 (each tick timed
//! alone with `Instant`, 100 000 ticks) are printed too, since the target (< 20 us) is per tick.

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use shaketable::Plant;
use shaketable::control::base::BaseLoopParams;
use shaketable::control::closed_loop::{ClosedLoop, ClosedLoopSetup, TrackingSetup};
use shaketable::control::dob::{DobParams, QFilterKind};
use shaketable::control::dof_state::DofState;
use shaketable::control::interlock::{
    InterlockInput, InterlockParams, LinkFlags, SafetySupervisor, TimingFlags,
};
use shaketable::control::sync::SyncParams;
use shaketable::experiment::scenario::FeedForward;
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::paper::models as paper;
use shaketable::plant::{MultiTablePlant, PlantParams};
use shaketable::types::{DofVec, N_DOF};

const N: usize = 200_000;

fn controller(dt: f64) -> ClosedLoop {
    let mut tracked = [false; N_DOF];
    tracked[2] = true;
    let mut models: Vec<[Option<shaketable::dsp::tf::DiscreteTf>; N_DOF]> =
        vec![Default::default(), Default::default()];
    models[0][2] = Some(paper::g_d());
    models[1][2] = Some(paper::g_d2());
    let setup = ClosedLoopSetup {
        base: vec![BaseLoopParams::paper_defaults(dt); 2],
        sync: Some(SyncParams::paper_asmc()),
        tracking: TrackingSetup {
            feedforward: FeedForward::Preview,
            observer: Some(DobParams::try_new(48.0, QFilterKind::Eq37, dt, 0).expect("DOB")),
            models,
            tracked,
            ..Default::default()
        },
        period_s: dt,
    };
    // 1.5 mm 20 Hz z sine (Fig. 24).
    let reference: Vec<_> = (0..N)
        .map(|k| {
            let mut p = DofVec::zeros();
            p[2] = 1.5e-3 * (std::f64::consts::TAU * 20.0 * k as f64 * dt).sin();
            DofState::at_rest(p)
        })
        .collect();
    ClosedLoop::try_new(&setup, reference).expect("controller")
}

fn bench(c: &mut Criterion) {
    let params = PlantParams::default();
    let dt = params.period;
    let mut plant = MultiTablePlant::try_new(params).expect("plant");
    let mut ctl = controller(dt);
    let mut cmds = vec![TableCommand::default(); 2];
    let mut meas = vec![TableMeasurement::default(); 2];
    let mut recorded = Vec::with_capacity(500);
    plant.step(&cmds, &mut meas).expect("plant");
    for k in 0..500 {
        ctl.tick(k, &meas, &mut cmds);
        // Valve commands clipped: this is a measurement source, not a closed-loop study.
        cmds.iter_mut()
            .for_each(|c| c.valve.iter_mut().for_each(|v| *v = v.clamp(-1.0, 1.0)));
        plant.step(&cmds, &mut meas).expect("plant");
        recorded.push(meas.clone());
    }
    let mut limits = InterlockParams::paper_defaults(dt);
    // Every check runs; none latches (a latched trip would skip nothing, but keep the path honest).
    limits.actuator_acceleration_ms2 *= 10.0;
    limits.dof_acceleration *= 10.0;
    limits.sync_error *= 10.0;
    let mut supervisor = SafetySupervisor::new(limits, 2.0, 2).expect("supervisor");
    let mut dof = [DofState::default(); 2];
    let mut k = 0usize;
    let mut tick = |k: usize, ctl: &mut ClosedLoop, sup: &mut SafetySupervisor, cmds: &mut [TableCommand]| {
        let m = &recorded[k % recorded.len()];
        ctl.tick(k % N, m, cmds);
        dof[0] = *ctl.base(0).dof_state();
        dof[1] = *ctl.base(1).dof_state();
        let input = InterlockInput {
            time_s: k as f64 * dt,
            measurements: m,
            commands: cmds,
            dof: &dof,
            link: LinkFlags::default(),
            timing: TimingFlags::default(),
        };
        black_box(sup.check(&input).expect("check"));
    };
    c.bench_function(
        "full dual-table tick (base+ASMC+preview ZPETC+DOB+interlock)",
        |b| {
            b.iter(|| {
                tick(k, &mut ctl, &mut supervisor, &mut cmds);
                k += 1;
            })
        },
    );
    let mut times = Vec::with_capacity(100_000);
    for _ in 0..100_000 {
        let t0 = Instant::now();
        tick(k, &mut ctl, &mut supervisor, &mut cmds);
        times.push(t0.elapsed().as_nanos() as f64 * 1e-3);
        k += 1;
    }
    times.sort_by(f64::total_cmp);
    eprintln!(
        "per tick over 100000 ticks: median {:.2} us, p99 {:.2} us, max {:.1} us (tripped: {})",
        times[50_000],
        times[99_000],
        times[99_999],
        supervisor.trip().is_some()
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
