//! The per-tick check of every limit, with the per-table memory and the latched trip.

use crate::io::{COMMAND_CHANNELS, MEASUREMENT_CHANNELS};
use crate::types::{DofVec, N_ACT, N_DOF};

use super::*;

/// Per-table memory of the previous tick, pre-allocated at construction.
#[derive(Debug, Clone, Copy)]
struct TableMemory {
    previous: [f64; MEASUREMENT_CHANNELS],
    unchanged: [u32; MEASUREMENT_CHANNELS],
    has_previous: bool,
    /// Ticks between `previous` and the current tick (> 1 after stale ticks).
    elapsed_ticks: u32,
}

impl Default for TableMemory {
    fn default() -> Self {
        Self {
            previous: [0.0; MEASUREMENT_CHANNELS],
            unchanged: [0; MEASUREMENT_CHANNELS],
            has_previous: false,
            elapsed_ticks: 1,
        }
    }
}

/// The interlock: validated limits, per-table memory, the latched trip.
#[derive(Debug, Clone)]
pub struct Interlock {
    params: InterlockParams,
    memory: Vec<TableMemory>,
    trip: Option<Trip>,
    /// Largest predicted sync error |e + de/dt t_response| per DOF over the tables and the ticks
    /// checked up to the trip (the margin a run kept to the sync limit).
    sync_predicted_peak: DofVec,
}

impl Interlock {
    /// Build for `num_tables` tables (>= 1). All memory is allocated here.
    pub fn new(params: InterlockParams, num_tables: usize) -> Result<Self, InterlockError> {
        params.validate()?;
        if num_tables == 0 {
            return Err(InterlockError::InvalidParam {
                field: "num_tables",
                reason: "must be >= 1",
            });
        }
        Ok(Self {
            params,
            memory: vec![TableMemory::default(); num_tables],
            trip: None,
            sync_predicted_peak: DofVec::zeros(),
        })
    }

    /// The limits.
    pub fn params(&self) -> &InterlockParams {
        &self.params
    }

    /// Number of tables watched.
    pub fn num_tables(&self) -> usize {
        self.memory.len()
    }

    /// The latched trip, if any.
    pub fn trip(&self) -> Option<&Trip> {
        self.trip.as_ref()
    }

    /// True once tripped (until [`Interlock::reset`]).
    pub fn is_tripped(&self) -> bool {
        self.trip.is_some()
    }

    /// Latch `trip` from outside the checks (e.g. the operator's stop) unless a trip is already
    /// latched; returns the latched trip (the first one wins, as for checked trips).
    pub fn latch(&mut self, trip: Trip) -> Trip {
        *self.trip.get_or_insert(trip)
    }

    /// Clear the latch, the per-table memory and the predicted sync peak (operator
    /// acknowledgement).
    pub fn reset(&mut self) {
        self.trip = None;
        self.memory.fill(TableMemory::default());
        self.sync_predicted_peak = DofVec::zeros();
    }

    /// Largest predicted sync error `|e + de/dt t_response|` per DOF (m, rad) over every table
    /// against table 0 and every tick checked until the trip (the tripping tick included): how
    /// close a run came to the sync limit, prediction included (with `sync_response_time_s` 0,
    /// the measured sync error's maximum). Non-finite estimates are left out.
    pub fn sync_predicted_peak(&self) -> &DofVec {
        &self.sync_predicted_peak
    }

    /// Run every check on this tick's values. Returns the latched trip (the first one ever seen),
    /// or `None` while all is well. Allocation-free. Runs the AVX2 build of the checks when the
    /// CPU has it (the same answers: comparisons and the same arithmetic, no FMA).
    pub fn check(&mut self, input: &InterlockInput<'_>) -> Result<Option<Trip>, InterlockError> {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::avx2_detected() {
            // SAFETY: `avx2_detected` said the CPU supports AVX2.
            return unsafe { self.check_avx2(input) };
        }
        self.check_body(input)
    }

    /// [`Self::check_body`] compiled with AVX2: the per-channel checks vectorise.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn check_avx2(&mut self, input: &InterlockInput<'_>) -> Result<Option<Trip>, InterlockError> {
        self.check_body(input)
    }

    /// [`Self::all_clear`] in the AVX2 build [`Self::check`] runs (the baseline build without
    /// AVX2), for the test that both builds agree with [`Self::evaluate`].
    #[cfg(test)]
    pub(super) fn all_clear_as_checked(&self, input: &InterlockInput<'_>) -> bool {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        unsafe fn avx2(interlock: &Interlock, input: &InterlockInput<'_>) -> bool {
            interlock.all_clear(input)
        }
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::avx2_detected() {
            // SAFETY: `avx2_detected` said the CPU supports AVX2.
            return unsafe { avx2(self, input) };
        }
        self.all_clear(input)
    }

    /// [`Self::check`].
    #[inline(always)]
    fn check_body(&mut self, input: &InterlockInput<'_>) -> Result<Option<Trip>, InterlockError> {
        let n = self.memory.len();
        for (field, got) in [
            ("measurements", input.measurements.len()),
            ("commands", input.commands.len()),
            ("dof", input.dof.len()),
        ] {
            if got != n {
                return Err(InterlockError::TableCount {
                    field,
                    got,
                    expected: n,
                });
            }
        }
        if self.trip.is_none() {
            self.track_sync_prediction(input);
        }
        // Memory is updated on every tick, even after a trip, so the stuck counters stay honest.
        let fresh = if self.all_clear(input) {
            None
        } else {
            self.evaluate(input)
        };
        self.update_memory(input);
        if self.trip.is_none() {
            self.trip = fresh;
        }
        Ok(self.trip)
    }

    #[inline(always)]
    fn track_sync_prediction(&mut self, input: &InterlockInput<'_>) {
        let tau = self.params.sync_response_time_s;
        let Some((reference, others)) = input.dof.split_first() else {
            return;
        };
        for d in others {
            for k in 0..N_DOF {
                let predicted = (d.pos[k] - reference.pos[k]) + (d.vel[k] - reference.vel[k]) * tau;
                // A non-finite estimate trips on its own (sensor or DOF checks); it is no margin.
                if predicted.is_finite() {
                    let peak = &mut self.sync_predicted_peak[k];
                    *peak = peak.max(predicted.abs());
                }
            }
        }
    }

    /// `true` only if [`Self::evaluate`] finds no violation: every condition of `evaluate`,
    /// with the same expressions on the same values, or-ed without early exit (selects, not
    /// branches, so the per-channel checks vectorise). A `false` may be conservative (a stuck
    /// counter at `u32::MAX`); the caller then runs `evaluate`, which finds the first violated
    /// check in its fixed order and builds the trip.
    #[inline(always)]
    pub(super) fn all_clear(&self, input: &InterlockInput<'_>) -> bool {
        let p = &self.params;
        let r = &p.sensor_ranges;
        let stale = input.link.consecutive_stale > 0;
        let mut violated = false;
        for (j, (m, c)) in input.measurements.iter().zip(input.commands).enumerate() {
            for &v in c.valve.iter().chain(c.balance_valve.iter()) {
                violated |= !v.is_finite();
            }
            let memory = &self.memory[j];
            let elapsed = p.period_s * f64::from(memory.elapsed_ticks);
            let motion_memory = memory.has_previous & !stale;
            let stuck_check = (p.stuck_samples > 0) & !stale;
            for i in 0..N_ACT {
                let commanded = c.valve[i].abs() > p.stuck_command_min;
                let (x, a) = (m.lvdt[i], m.accel[i]);
                let (pa, pb) = (m.pressure_a[i], m.pressure_b[i]);
                // Sensor faults: not finite, out of the transducer range, stuck while driven.
                for (k, v, lo, hi) in [
                    (i, x, -r.lvdt_m, r.lvdt_m),
                    (8 + i, a, -r.accel_ms2, r.accel_ms2),
                    (16 + i, pa, r.pressure_min_pa, r.pressure_max_pa),
                    (24 + i, pb, r.pressure_min_pa, r.pressure_max_pa),
                ] {
                    let unchanged = memory.has_previous & (v.to_bits() == memory.previous[k].to_bits());
                    let stuck =
                        unchanged & commanded & (memory.unchanged[k].saturating_add(1) >= p.stuck_samples);
                    violated |= !v.is_finite() | (v < lo) | (v > hi) | (stuck_check & stuck);
                }
                // Chamber pressures, actuator stroke, velocity and acceleration.
                for pressure in [pa, pb] {
                    violated |=
                        (pressure < p.chamber_pressure_min_pa) | (pressure > p.chamber_pressure_max_pa);
                }
                let v = (x - memory.previous[i]) / elapsed;
                violated |= (x.abs() > p.actuator_stroke_m[i])
                    | (motion_memory & (v.abs() > p.actuator_velocity_ms[i]))
                    | (a.abs() > p.actuator_acceleration_ms2[i]);
            }
            for &pressure in m.balance_pressure.iter() {
                violated |= !pressure.is_finite()
                    | (pressure < r.pressure_min_pa)
                    | (pressure > r.pressure_max_pa)
                    | (pressure < p.balance_pressure_min_pa)
                    | (pressure > p.balance_pressure_max_pa);
            }
            let d = &input.dof[j];
            let reference = &input.dof[0];
            let tau = p.sync_response_time_s;
            for k in 0..N_DOF {
                let e = d.pos[k] - reference.pos[k];
                let predicted = e + (d.vel[k] - reference.vel[k]) * tau;
                violated |= exceeds(d.pos[k], p.dof_position[k])
                    | exceeds(d.vel[k], p.dof_velocity[k])
                    | exceeds(d.acc[k], p.dof_acceleration[k])
                    | ((j > 0) & (exceeds(e, p.sync_error[k]) | exceeds(predicted, p.sync_error[k])));
            }
        }
        let link = input.link;
        let overruns = input.timing.consecutive_overruns;
        violated |= (p.max_consecutive_stale > 0) & (link.consecutive_stale >= p.max_consecutive_stale);
        violated |= link.late_frames > p.max_late_frames;
        violated |= (p.max_consecutive_overruns > 0) & (overruns >= p.max_consecutive_overruns);
        !violated
    }

    pub(super) fn evaluate(&self, input: &InterlockInput<'_>) -> Option<Trip> {
        let p = &self.params;
        let t = input.time_s;
        let trip = |cause, table: Option<usize>, channel: Option<usize>, value, limit| {
            Some(Trip {
                cause,
                table,
                channel,
                value,
                limit,
                time_s: t,
                sync_error_measured: None,
                sync_error_rate: None,
            })
        };
        for (j, (m, c)) in input.measurements.iter().zip(input.commands).enumerate() {
            let mut ch = [0.0; MEASUREMENT_CHANNELS];
            m.to_channels(&mut ch);
            let mut cmd = [0.0; COMMAND_CHANNELS];
            c.to_channels(&mut cmd);
            if let Some(k) = cmd.iter().position(|v| !v.is_finite()) {
                return trip(TripCause::CommandNotFinite, Some(j), Some(k), cmd[k], 1.0);
            }
            if let Some(k) = ch.iter().position(|v| !v.is_finite()) {
                return trip(TripCause::SensorNotFinite, Some(j), Some(k), ch[k], f64::NAN);
            }
            for (k, &v) in ch.iter().enumerate() {
                let (lo, hi) = self.sensor_range(k);
                if v < lo || v > hi {
                    let limit = if v < lo { lo } else { hi };
                    return trip(TripCause::SensorOutOfRange, Some(j), Some(k), v, limit);
                }
            }
            // A held (stale) measurement is not a new sample: no stuck or velocity check on it.
            let stale = input.link.consecutive_stale > 0;
            if p.stuck_samples > 0 && !stale {
                let memory = &self.memory[j];
                for (k, &v) in ch.iter().enumerate() {
                    let Some(act) = actuator_of_channel(k) else {
                        continue;
                    };
                    let unchanged = memory.has_previous && v.to_bits() == memory.previous[k].to_bits();
                    let commanded = c.valve[act].abs() > p.stuck_command_min;
                    if unchanged && commanded && memory.unchanged[k] + 1 >= p.stuck_samples {
                        return trip(
                            TripCause::SensorStuck,
                            Some(j),
                            Some(k),
                            f64::from(memory.unchanged[k] + 1),
                            f64::from(p.stuck_samples),
                        );
                    }
                }
            }
            for i in 0..N_ACT {
                for (side, pressure) in [(0, m.pressure_a[i]), (N_ACT, m.pressure_b[i])] {
                    if pressure < p.chamber_pressure_min_pa {
                        return trip(
                            TripCause::ChamberPressureLow,
                            Some(j),
                            Some(i + side),
                            pressure,
                            p.chamber_pressure_min_pa,
                        );
                    }
                    if pressure > p.chamber_pressure_max_pa {
                        return trip(
                            TripCause::ChamberPressureHigh,
                            Some(j),
                            Some(i + side),
                            pressure,
                            p.chamber_pressure_max_pa,
                        );
                    }
                }
            }
            for (i, &pressure) in m.balance_pressure.iter().enumerate() {
                if pressure < p.balance_pressure_min_pa {
                    return trip(
                        TripCause::BalancePressureLow,
                        Some(j),
                        Some(i),
                        pressure,
                        p.balance_pressure_min_pa,
                    );
                }
                if pressure > p.balance_pressure_max_pa {
                    return trip(
                        TripCause::BalancePressureHigh,
                        Some(j),
                        Some(i),
                        pressure,
                        p.balance_pressure_max_pa,
                    );
                }
            }
            for i in 0..N_ACT {
                let x = m.lvdt[i];
                if x.abs() > p.actuator_stroke_m[i] {
                    return trip(
                        TripCause::ActuatorStroke,
                        Some(j),
                        Some(i),
                        x,
                        p.actuator_stroke_m[i],
                    );
                }
                let memory = &self.memory[j];
                if memory.has_previous && !stale {
                    // Over the ticks since the last fresh sample (1 unless the link was stale).
                    let elapsed = p.period_s * f64::from(memory.elapsed_ticks);
                    let v = (x - memory.previous[i]) / elapsed;
                    if v.abs() > p.actuator_velocity_ms[i] {
                        return trip(
                            TripCause::ActuatorVelocity,
                            Some(j),
                            Some(i),
                            v,
                            p.actuator_velocity_ms[i],
                        );
                    }
                }
                let a = m.accel[i];
                if a.abs() > p.actuator_acceleration_ms2[i] {
                    return trip(
                        TripCause::ActuatorAcceleration,
                        Some(j),
                        Some(i),
                        a,
                        p.actuator_acceleration_ms2[i],
                    );
                }
            }
            let d = &input.dof[j];
            let dof_checks = [
                (TripCause::DofPosition, &d.pos, &p.dof_position),
                (TripCause::DofVelocity, &d.vel, &p.dof_velocity),
                (TripCause::DofAcceleration, &d.acc, &p.dof_acceleration),
            ];
            for (cause, values, limits) in dof_checks {
                for k in 0..N_DOF {
                    if exceeds(values[k], limits[k]) {
                        return trip(cause, Some(j), Some(k), values[k], limits[k]);
                    }
                }
            }
            if j > 0 {
                let reference = &input.dof[0];
                let sync = |cause, k: usize, value, e, rate| {
                    trip(cause, Some(j), Some(k), value, p.sync_error[k]).map(|t| Trip {
                        sync_error_measured: Some(e),
                        sync_error_rate: Some(rate),
                        ..t
                    })
                };
                // The measured error first: a trip beyond the limit is reported as such.
                for k in 0..N_DOF {
                    let e = d.pos[k] - reference.pos[k];
                    if exceeds(e, p.sync_error[k]) {
                        let rate = d.vel[k] - reference.vel[k];
                        return sync(TripCause::SyncError, k, e, e, rate);
                    }
                }
                for k in 0..N_DOF {
                    let e = d.pos[k] - reference.pos[k];
                    let rate = d.vel[k] - reference.vel[k];
                    let predicted = e + rate * p.sync_response_time_s;
                    if exceeds(predicted, p.sync_error[k]) {
                        return sync(TripCause::SyncErrorPredicted, k, predicted, e, rate);
                    }
                }
            }
        }
        let link = input.link;
        if p.max_consecutive_stale > 0 && link.consecutive_stale >= p.max_consecutive_stale {
            return trip(
                TripCause::LinkLoss,
                None,
                None,
                f64::from(link.consecutive_stale),
                f64::from(p.max_consecutive_stale),
            );
        }
        if link.late_frames > p.max_late_frames {
            return trip(
                TripCause::LateFrames,
                None,
                None,
                link.late_frames as f64,
                p.max_late_frames as f64,
            );
        }
        let overruns = input.timing.consecutive_overruns;
        if p.max_consecutive_overruns > 0 && overruns >= p.max_consecutive_overruns {
            return trip(
                TripCause::ControllerOverrun,
                None,
                None,
                f64::from(overruns),
                f64::from(p.max_consecutive_overruns),
            );
        }
        None
    }

    #[inline(always)]
    fn update_memory(&mut self, input: &InterlockInput<'_>) {
        let threshold = self.params.stuck_command_min;
        if input.link.consecutive_stale > 0 {
            for memory in &mut self.memory {
                memory.elapsed_ticks = memory.elapsed_ticks.saturating_add(1);
            }
            return;
        }
        for ((memory, m), c) in self.memory.iter_mut().zip(input.measurements).zip(input.commands) {
            let mut ch = [0.0; MEASUREMENT_CHANNELS];
            m.to_channels(&mut ch);
            let has_previous = memory.has_previous;
            let channels = ch.iter().zip(&memory.previous).zip(memory.unchanged.iter_mut());
            for (k, ((value, previous), count)) in channels.enumerate() {
                let unchanged = has_previous && value.to_bits() == previous.to_bits();
                let commanded = actuator_of_channel(k).is_some_and(|a| c.valve[a].abs() > threshold);
                *count = if unchanged && commanded {
                    count.saturating_add(1)
                } else {
                    0
                };
            }
            memory.previous = ch;
            memory.has_previous = true;
            memory.elapsed_ticks = 1;
        }
    }

    /// Transducer range of a measurement wire channel.
    fn sensor_range(&self, k: usize) -> (f64, f64) {
        let r = &self.params.sensor_ranges;
        match k {
            0..8 => (-r.lvdt_m, r.lvdt_m),
            8..16 => (-r.accel_ms2, r.accel_ms2),
            _ => (r.pressure_min_pa, r.pressure_max_pa),
        }
    }
}

/// |value| > limit, or value is NaN (a NaN estimate must trip, not pass silently).
fn exceeds(value: f64, limit: f64) -> bool {
    value.is_nan() || value.abs() > limit
}

/// Actuator whose valve drives a measurement wire channel (None for balance pressures, which
/// follow their own valves and are checked only for range).
fn actuator_of_channel(k: usize) -> Option<usize> {
    (k < 32).then_some(k % N_ACT)
}
