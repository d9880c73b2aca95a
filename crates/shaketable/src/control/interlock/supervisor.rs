//! The interlock and the ramp-down wired together for any loop.

use serde::Serialize;

use crate::control::dof_state::DofState;
use crate::types::DofVec;

use super::*;

/// What the supervised loop should do this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SupervisorMode {
    /// No trip: follow the test reference.
    Running,
    /// Tripped: follow the ramp-down reference (sync control on while every table has authority).
    RampingDown,
    /// The ramp has reached rest: hold zero; the run may end.
    AtRest,
}

/// Consecutive ticks with a valve held at full opening after which a table counts as having
/// lost authority during the ramp-down: 5 ms, half the ~10 ms time constant of a 15 Hz
/// displacement loop. A valve stuck open drives its actuator at the full rated velocity
/// (0.55 m/s vertical), 1.55 mm of stroke per 2.8 ms, i.e. 2 mrad of tilt over the 0.775 m
/// arm: the follower must start within a few ticks. (A healthy table that saturates while
/// braking is followed by the other for the rest of the ramp, which keeps them together too.)
pub const AUTHORITY_SATURATION_TICKS: u32 = 5;

/// The interlock and the ramp-down wired together, for any loop (offline or real time):
///
/// ```text
///   every tick:  mode = supervisor.reference_states(t, &mut reference)  // ramp overrides after a trip
///                controller(reference, sync on iff supervisor.sync_enabled()) -> commands
///                plant -> measurements, DOF estimates
///                supervisor.check(&input)                               // a first trip starts the ramp
/// ```
///
/// ## The shutdown
///
/// On the first trip the ramp ([`RampDown`]) starts from the mean measured DOF state of the
/// tables, `p0 = mean_j q_j(t0)`, `v0 = mean_j q'_j(t0)`, and **every table gets the same
/// reference** `p(t)`: the reference sync error is zero from the first ramp tick, and the
/// measured one is the difference of the tables' tracking errors only, which their loops and
/// the sync law (kept on) remove.
///
/// **A table that has lost authority** cannot follow any reference: its supply pressure is gone
/// (a chamber or balance pressure trip names it), its controller has stopped driving it (the
/// loop reports it with [`SafetySupervisor::mark_lost_authority`], e.g. a base loop that sends
/// zero commands after a non-finite measurement), an actuator motion limit is crossed by it alone
/// (the same actuator of every other table under half the limit: its own motion, e.g. a valve
/// stuck open, not the drive's), or its valves stay at full opening for
/// [`AUTHORITY_SATURATION_TICKS`] ticks during the ramp (a valve stuck open, a table that
/// cannot brake as hard as the other). The specimen is protected only if the tables move
/// together, so when exactly one table `l` has lost authority it becomes the leader: the ramp
/// starts from its state, it keeps the ramp as its own reference (whatever authority it has
/// left works towards rest), and every other table follows its measured motion,
/// `r_j(t) = q_l(t)` (position, velocity, acceleration estimates). The cross-coupled sync law
/// is then switched off ([`SafetySupervisor::sync_enabled`]): a follower already tracks the
/// leader directly, and adding the sync correction `u_j ~ -(q_j - q_l)` on top of
/// `r_j = q_l` would double its gain on the sync error. When several tables lose authority
/// there is nobody to follow: the common ramp stays. The leader, once chosen, is kept.
#[derive(Debug, Clone)]
pub struct SafetySupervisor {
    interlock: Interlock,
    ramp: RampDown,
    /// Latest DOF estimates seen by `check`.
    latest: Vec<DofState>,
    /// LVDTs of the previous `check`, per table (for the actuator velocities).
    previous_lvdt: Vec<crate::types::ActVec>,
    /// Tables reported or found to have lost authority.
    lost: Vec<bool>,
    /// Consecutive ramp ticks with a saturated valve, per table.
    saturated_ticks: Vec<u32>,
    leader: Option<usize>,
}

impl SafetySupervisor {
    /// Validate `params`, build the ramp of `ramp_duration_s` for `num_tables` tables. The ramp
    /// brakes at half the DOF acceleration limit (the other half is the tracking loops' margin)
    /// and stops within the DOF position limit.
    pub fn new(
        params: InterlockParams,
        ramp_duration_s: f64,
        num_tables: usize,
    ) -> Result<Self, InterlockError> {
        let ramp = RampDown::with_braking(
            ramp_duration_s,
            num_tables,
            params.dof_acceleration * 0.5,
            params.dof_position,
        )?;
        Ok(Self {
            interlock: Interlock::new(params, num_tables)?,
            ramp,
            latest: vec![DofState::default(); num_tables],
            previous_lvdt: vec![crate::types::ActVec::zeros(); num_tables],
            lost: vec![false; num_tables],
            saturated_ticks: vec![0; num_tables],
            leader: None,
        })
    }

    /// The mode at `time_s`; when ramping (or at rest) `reference` is overwritten with every
    /// table's ramp position (see [`SafetySupervisor::reference_states`]).
    pub fn reference(&self, time_s: f64, reference: &mut [DofVec]) -> Result<SupervisorMode, InterlockError> {
        self.check_len("reference", reference.len())?;
        let Some(common) = self.ramp.state(time_s) else {
            return Ok(SupervisorMode::Running);
        };
        for (j, r) in reference.iter_mut().enumerate() {
            *r = self.table_reference(j, &common).pos;
        }
        Ok(self.mode(time_s))
    }

    /// The mode at `time_s`; when ramping (or at rest) `reference` is overwritten with every
    /// table's ramp state (position, velocity, acceleration): the common trajectory, or the
    /// leader's measured state for the followers of a table that has lost authority.
    pub fn reference_states(
        &self,
        time_s: f64,
        reference: &mut [DofState],
    ) -> Result<SupervisorMode, InterlockError> {
        self.check_len("reference", reference.len())?;
        let Some(common) = self.ramp.state(time_s) else {
            return Ok(SupervisorMode::Running);
        };
        for (j, r) in reference.iter_mut().enumerate() {
            *r = self.table_reference(j, &common);
        }
        Ok(self.mode(time_s))
    }

    fn table_reference(&self, j: usize, common: &DofState) -> DofState {
        match self.leader {
            Some(l) if l != j => {
                let q = self.latest[l];
                if q.is_finite() { q } else { *common }
            }
            _ => *common,
        }
    }

    fn mode(&self, time_s: f64) -> SupervisorMode {
        if self.ramp.is_done(time_s) {
            SupervisorMode::AtRest
        } else {
            SupervisorMode::RampingDown
        }
    }

    fn check_len(&self, field: &'static str, got: usize) -> Result<(), InterlockError> {
        if got == self.latest.len() {
            Ok(())
        } else {
            Err(InterlockError::TableCount {
                field,
                got,
                expected: self.latest.len(),
            })
        }
    }

    /// True while the cross-coupled sync law should act: no table has been found to have lost
    /// authority (see the type doc).
    pub fn sync_enabled(&self) -> bool {
        self.leader.is_none()
    }

    /// The table the others follow, once one has lost authority.
    pub fn leader(&self) -> Option<usize> {
        self.leader
    }

    /// Report that table `table` has lost authority (its controller no longer drives it). Takes
    /// effect at the trip or at once if already ramping. Out-of-range indices are ignored.
    pub fn mark_lost_authority(&mut self, table: usize) {
        if let Some(l) = self.lost.get_mut(table) {
            *l = true;
        }
        if self.ramp.is_active() {
            self.choose_leader();
        }
    }

    fn choose_leader(&mut self) {
        if self.leader.is_some() {
            return;
        }
        let mut lost = self.lost.iter().enumerate().filter(|(_, l)| **l);
        if let (Some((j, _)), None) = (lost.next(), lost.next())
            && self.lost.len() > 1
        {
            self.leader = Some(j);
        }
    }

    /// Check this tick; on the first trip start the ramp from the tables' measured states
    /// (`input.dof`): their mean, or the state of the one table that has lost authority. During
    /// the ramp, watch the valves for lost authority. Returns the latched trip. Allocation-free.
    pub fn check(&mut self, input: &InterlockInput<'_>) -> Result<Option<Trip>, InterlockError> {
        self.check_len("dof", input.dof.len())?;
        let trip = self.interlock.check(input)?;
        self.latest.copy_from_slice(input.dof);
        let Some(t) = trip else {
            self.remember_lvdt(input);
            return Ok(None);
        };
        if self.ramp.is_active() {
            for (j, c) in input.commands.iter().enumerate().take(self.lost.len()) {
                let full = c.valve.iter().any(|u| u.abs() >= 1.0);
                self.saturated_ticks[j] = if full { self.saturated_ticks[j] + 1 } else { 0 };
                if self.saturated_ticks[j] >= AUTHORITY_SATURATION_TICKS {
                    self.lost[j] = true;
                }
            }
            self.choose_leader();
            self.remember_lvdt(input);
            return Ok(trip);
        }
        use TripCause::*;
        if let (Some(j), ChamberPressureLow | ChamberPressureHigh | BalancePressureLow | BalancePressureHigh) =
            (t.table, t.cause)
            && j < self.lost.len()
        {
            self.lost[j] = true;
        }
        if let (Some(j), Some(ch), ActuatorAcceleration | ActuatorVelocity | ActuatorStroke) =
            (t.table, t.channel, t.cause)
            && self.is_own_motion(input, j, ch, &t)
        {
            self.lost[j] = true;
        }
        self.choose_leader();
        let start = match self.leader {
            Some(l) => self.latest[l],
            None => mean_state(&self.latest, input.measurements),
        };
        self.ramp.start(t.time_s, &start);
        self.remember_lvdt(input);
        Ok(trip)
    }

    /// Trip from outside the checks (the operator's stop): latch `trip` unless one is latched and
    /// start the ramp from the tables' last measured states, exactly as a checked trip does.
    pub fn trip_external(&mut self, trip: Trip) -> Result<Trip, InterlockError> {
        let latched = self.interlock.latch(trip);
        if !self.ramp.is_active() {
            self.choose_leader();
            let start = match self.leader {
                Some(l) => self.latest[l],
                None => mean_state(&self.latest, &[]),
            };
            self.ramp.start(latched.time_s, &start);
        }
        Ok(latched)
    }

    /// True when actuator `ch` of table `j` crossed its limit while the same actuator of every
    /// other table is under half of it: the motion is that table's own (a valve stuck open, a
    /// cylinder running away), not the drive's, which moves every table alike.
    fn is_own_motion(&self, input: &InterlockInput<'_>, j: usize, ch: usize, t: &Trip) -> bool {
        if self.lost.len() < 2 || ch >= crate::types::N_ACT {
            return false;
        }
        let half = 0.5 * t.limit.abs();
        let period = self.interlock.params().period_s;
        input.measurements.iter().enumerate().all(|(i, m)| {
            let value = match t.cause {
                TripCause::ActuatorAcceleration => m.accel[ch],
                TripCause::ActuatorVelocity => (m.lvdt[ch] - self.previous_lvdt[i][ch]) / period,
                _ => m.lvdt[ch],
            };
            i == j || value.abs() < half
        })
    }

    fn remember_lvdt(&mut self, input: &InterlockInput<'_>) {
        for (p, m) in self.previous_lvdt.iter_mut().zip(input.measurements) {
            if m.lvdt.iter().all(|x| x.is_finite()) {
                *p = m.lvdt;
            }
        }
    }

    /// The latched trip.
    pub fn trip(&self) -> Option<&Trip> {
        self.interlock.trip()
    }

    /// The interlock.
    pub fn interlock(&self) -> &Interlock {
        &self.interlock
    }

    /// The ramp.
    pub fn ramp(&self) -> &RampDown {
        &self.ramp
    }
}

/// Mean of the tables' states, leaving out the tables whose measurement is not finite (their
/// estimate is built on a dead sensor) unless every table's is, and any non-finite component.
fn mean_state(states: &[DofState], measurements: &[crate::io::TableMeasurement]) -> DofState {
    let any_sound = measurements.iter().any(|m| m.is_finite());
    let sound = |i: usize| !any_sound || measurements.get(i).is_none_or(|m| m.is_finite());
    let mean = |f: &dyn Fn(&DofState) -> &DofVec| {
        let mut sum = DofVec::zeros();
        let mut n = DofVec::zeros();
        for (_, s) in states.iter().enumerate().filter(|(i, _)| sound(*i)) {
            for (j, v) in f(s).iter().enumerate() {
                if v.is_finite() {
                    sum[j] += v;
                    n[j] += 1.0;
                }
            }
        }
        sum.zip_map(&n, |s, n| if n > 0.0 { s / n } else { 0.0 })
    };
    DofState::new(mean(&|s| &s.pos), mean(&|s| &s.vel), mean(&|s| &s.acc))
}
