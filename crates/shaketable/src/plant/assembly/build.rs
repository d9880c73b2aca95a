//! Building the plant: the realised tables (spreads and sensor offsets drawn), the specimens
//! with their static preloads, and the initial state.

use super::*;

impl MultiTablePlant {
    /// Build and validate.
    pub fn try_new(params: PlantParams) -> Result<Self, PlantError> {
        params.validate()?;
        let n = params.num_tables;
        let mut sampler = SpreadSampler::new(params.seed);
        let spreads = params.spreads;
        let sensors = params.sensors;
        let geometry = TableGeometry::from_layout(&params.table.layout);
        let rest_length: [f64; N_ACT] =
            std::array::from_fn(|i| (geometry.table_hinge[i] - geometry.base_hinge[i]).norm());
        let mut tables = Vec::with_capacity(n);
        for _ in 0..n {
            let factors = sampler.table_factors(&spreads);
            let actuators: [ActuatorParams; N_ACT] = std::array::from_fn(|i| {
                let mut a = if i < 4 { params.horizontal } else { params.vertical };
                sampler.perturb_actuator(&mut a, &spreads, factors);
                a
            });
            let mut table = params.table;
            if table.payload.mass > 0.0 {
                table.payload.com += sampler.planar_offset(spreads.payload_eccentricity);
            }
            let body = table.body();
            let mass_inv = body.mass_matrix().try_inverse().ok_or_else(|| ParamError {
                field: "table.platform.inertia".into(),
                value: 0.0,
                reason: "mass matrix is singular",
            })?;
            let dac_offset = std::array::from_fn(|_| sampler.offset(spreads.da_offset));
            let lvdt_offset = std::array::from_fn(|_| sampler.offset(sensors.lvdt.offset_rms));
            let accel_offset = std::array::from_fn(|_| sampler.offset(sensors.accel.offset_rms));
            let pa_offset = std::array::from_fn(|_| sampler.offset(sensors.pressure.offset_rms));
            let pb_offset = std::array::from_fn(|_| sampler.offset(sensors.pressure.offset_rms));
            let balance_offset = std::array::from_fn(|_| sampler.offset(sensors.balance_pressure.offset_rms));
            tables.push(TableModel {
                actuators,
                kernels: actuators.map(|a| ActuatorKernel::new(&a)),
                bank: ActuatorBank::new(&actuators.map(|a| ActuatorKernel::new(&a))),
                geometry: geometry.clone(),
                rest_length,
                body,
                mass_inv,
                supply: params.supply,
                balance_valve_gain: land_gain(params.balance.valve_rated_flow, 7e6),
                initial_balance_pressure: 0.0,
                dac_offset,
                lvdt_offset,
                accel_offset,
                pa_offset,
                pb_offset,
                balance_offset,
            });
        }
        // Specimens and their static preloads.
        let origin = |t: usize| {
            Vector3::new(
                (t as f64 - (n as f64 - 1.0) / 2.0) * params.table_spacing,
                0.0,
                0.0,
            )
        };
        let top = Vector3::new(0.0, 0.0, params.table.top_height);
        let mut table_load = vec![0.0; n];
        let mut specimens = Vec::with_capacity(params.specimens.len());
        for s in &params.specimens {
            let body = s.body_about_plate_base();
            let centre = (origin(s.table_a) + origin(s.table_b)) / 2.0 + top;
            let com_world = centre + body.com;
            let r_sa = origin(s.table_a) + top - com_world;
            let r_sb = origin(s.table_b) + top - com_world;
            let w = body.mass * G;
            // Lever rule along the line joining the attachments: f_a + f_b = W, f_a r_a + f_b r_b = 0.
            let axis = (r_sb - r_sa).normalize();
            let (la, lb) = (r_sa.dot(&axis), r_sb.dot(&axis));
            let f_a = w * lb / (lb - la);
            let f_b = w - f_a;
            let f0a = Vector3::new(0.0, 0.0, f_a);
            let f0b = Vector3::new(0.0, 0.0, f_b);
            let residual = r_sa.cross(&f0a) + r_sb.cross(&f0b);
            let tau0 = -residual / 2.0;
            table_load[s.table_a] += f_a;
            table_load[s.table_b] += f_b;
            specimens.push(SpecimenModel {
                mass: body.mass,
                inertia_inv: body.inertia.map(|i| 1.0 / i.max(1e-9)),
                links: [
                    Link {
                        table: s.table_a,
                        r_t: top,
                        r_s: r_sa,
                        f0: f0a,
                        tau0,
                    },
                    Link {
                        table: s.table_b,
                        r_t: top,
                        r_s: r_sb,
                        f0: f0b,
                        tau0,
                    },
                ],
                k_t: s.link_stiffness,
                c_t: s.link_damping,
                k_r: s.link_rotational_stiffness,
                c_r: s.link_rotational_damping,
            });
        }
        for (t, table) in tables.iter_mut().enumerate() {
            let weight = table.body.mass * G + table_load[t];
            table.initial_balance_pressure = weight / (N_BALANCE as f64 * params.balance.area);
        }
        let total = n * TABLE_STATES + specimens.len() * SPECIMEN_STATES;
        let model = Model {
            specimens,
            bulk_modulus: params.oil.bulk_modulus,
            balance: params.balance,
            accumulator: AccumulatorCurve::new(&params.balance.accumulators, params.oil.bulk_modulus),
            balance_line_conductance: 1.0 / params.balance.line_resistance,
            inv_balance_valve_time_constant: 1.0 / params.balance.valve_time_constant,
            fixed_pole: fixed_pole(&tables, &params.balance),
            commands: vec![TableCommand::default(); n],
            stuck: vec![[None; N_ACT]; n],
            avx2: avx2_detected(),
            tables,
        };
        let mut plant = Self {
            dof: DofMatrices::from_geometry(&geometry),
            model,
            state: vec![0.0; total],
            initial_state: vec![0.0; total],
            k: std::array::from_fn(|_| vec![0.0; total]),
            stage: vec![0.0; total],
            frozen: vec![Frozen::default(); n],
            outputs: vec![TableOutputs::default(); n],
            link_wrench: vec![[0.0; 6]; n],
            truth: vec![TableTruth::default(); n],
            noise: ChaCha8Rng::seed_from_u64(params.seed ^ 0x5eed_5eed),
            time: 0.0,
            refinements: 0,
            k1_current: false,
            params,
        };
        plant.build_initial_state();
        plant.reset();
        Ok(plant)
    }

    fn build_initial_state(&mut self) {
        let y = &mut self.initial_state;
        y.fill(0.0);
        for (t, table) in self.model.tables.iter().enumerate() {
            let base = t * TABLE_STATES;
            for (i, a) in table.actuators.iter().enumerate() {
                let rest = a.rest_state(&table.supply);
                for (s, v) in rest.into_iter().enumerate() {
                    y[base + act(s, i)] = v;
                }
            }
            let p0 = self
                .params
                .balance
                .initial_pressure(table.initial_balance_pressure);
            for j in 0..N_BALANCE {
                y[base + BAL_P + j] = p0;
            }
            y[base + ACC] = p0;
        }
    }
}
