//! The parameter space of `shaketable sweep`: the parameter names, parsing and validation of
//! `--param` / `--grid`, the rows of a sweep (grid points x random draws) and how a row's values
//! edit the resolved plant parameters and controller setup.

use anyhow::bail;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use shaketable::experiment::scenario::VariantSpec;
use shaketable::plant::PlantParams;

/// Largest number of rows (grid points x draws) of one sweep.
pub const MAX_ROWS: usize = 100_000;
/// Largest number of values of one `--grid`.
pub const MAX_GRID_VALUES: usize = 10_000;
/// Largest plant seed a parameter can take (integers above 2^53 are not exact in f64).
pub const MAX_SEED: f64 = 9_007_199_254_740_992.0;
/// Largest relative spread the plant accepts (`SpreadParams::validate`).
pub const MAX_SPREAD: f64 = 0.3;
/// Range of a scale factor: wider is not the same machine any more (and `1e-300` would only
/// make the simulation fail).
pub const SCALE_RANGE: (f64, f64) = (1e-3, 1e3);

/// A sweepable parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// Factor on the mass of every specimen (plates and top cylinder).
    SpecimenMassScale,
    /// Factor on the oil's effective bulk modulus.
    BulkModulusScale,
    /// Relative standard deviation of the per-valve flow-gain spread (`spreads.valve_gain`).
    ValveGainSpread,
    /// Relative standard deviation of the table-common flow-gain spread
    /// (`spreads.table_valve_gain`).
    TableValveGain,
    /// Relative standard deviation of the per-valve pilot time constant
    /// (`spreads.pilot_time_constant`).
    PilotTimeConstantSpread,
    /// Relative standard deviation of the table-common pilot time constant
    /// (`spreads.table_pilot_time_constant`).
    TablePilotTimeConstant,
    /// Factor on the synchronization gain k of every variant with sync control.
    SyncKScale,
    /// The plant seed (spreads, sensor offsets, noise).
    PlantSeed,
}

/// How a parameter's values are checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// A positive factor within [`SCALE_RANGE`].
    Scale,
    /// A relative standard deviation in 0..=[`MAX_SPREAD`].
    Spread,
    /// A non-negative integer up to [`MAX_SEED`].
    Seed,
}

impl Param {
    /// Every parameter, in the order of the documentation.
    pub const ALL: [Param; 8] = [
        Param::SpecimenMassScale,
        Param::BulkModulusScale,
        Param::ValveGainSpread,
        Param::TableValveGain,
        Param::PilotTimeConstantSpread,
        Param::TablePilotTimeConstant,
        Param::SyncKScale,
        Param::PlantSeed,
    ];

    /// The name on the command line and in the outputs.
    pub fn name(self) -> &'static str {
        match self {
            Param::SpecimenMassScale => "specimen_mass_scale",
            Param::BulkModulusScale => "bulk_modulus_scale",
            Param::ValveGainSpread => "valve_gain_spread",
            Param::TableValveGain => "table_valve_gain",
            Param::PilotTimeConstantSpread => "pilot_time_constant_spread",
            Param::TablePilotTimeConstant => "table_pilot_time_constant",
            Param::SyncKScale => "sync_k_scale",
            Param::PlantSeed => "plant_seed",
        }
    }

    /// One line of documentation (unit and what it edits).
    pub fn help(self) -> &'static str {
        match self {
            Param::SpecimenMassScale => {
                "factor (1 = the scenario's) on the mass of every specimen, plates and top cylinder [-]"
            }
            Param::BulkModulusScale => {
                "factor (1 = the scenario's, default 1.4 GPa) on the oil's effective bulk modulus [-]"
            }
            Param::ValveGainSpread => {
                "relative std of the per-valve flow-gain spread, plant.spreads.valve_gain (default 0.03), 0..0.3 [-]"
            }
            Param::TableValveGain => {
                "relative std of the table-to-table flow-gain spread, plant.spreads.table_valve_gain (default 0.06), 0..0.3 [-]"
            }
            Param::PilotTimeConstantSpread => {
                "relative std of the per-valve pilot time constant, plant.spreads.pilot_time_constant (default 0.10), 0..0.3 [-]"
            }
            Param::TablePilotTimeConstant => {
                "relative std of the table-to-table pilot time constant, plant.spreads.table_pilot_time_constant (default 0.10), 0..0.3 [-]"
            }
            Param::SyncKScale => {
                "factor on the sync reaching-law gain k of every sync variant (as resolved: scenario, parameter file or Table 4) [-]"
            }
            Param::PlantSeed => {
                "the plant seed (integer: spreads, sensor offsets, noise); replaces the default seed S + sample"
            }
        }
    }

    fn kind(self) -> Kind {
        match self {
            Param::SpecimenMassScale | Param::BulkModulusScale | Param::SyncKScale => Kind::Scale,
            Param::ValveGainSpread
            | Param::TableValveGain
            | Param::PilotTimeConstantSpread
            | Param::TablePilotTimeConstant => Kind::Spread,
            Param::PlantSeed => Kind::Seed,
        }
    }

    /// The parameter called `name`; the error lists the valid names.
    pub fn from_name(name: &str) -> Result<Param, String> {
        Param::ALL.into_iter().find(|p| p.name() == name).ok_or_else(|| {
            format!(
                "unknown parameter `{name}` (valid: {})",
                Param::ALL.map(Param::name).join(", ")
            )
        })
    }

    /// Check one value of this parameter.
    fn check(self, v: f64) -> Result<(), String> {
        let name = self.name();
        if !v.is_finite() {
            return Err(format!("{name}: {v} is not a finite number"));
        }
        match self.kind() {
            Kind::Scale => {
                let (lo, hi) = SCALE_RANGE;
                if !(lo..=hi).contains(&v) {
                    return Err(format!("{name}: {v} is outside {lo}..{hi} (a positive factor)"));
                }
            }
            Kind::Spread => {
                if !(0.0..=MAX_SPREAD).contains(&v) {
                    return Err(format!(
                        "{name}: {v} is outside 0..{MAX_SPREAD} (a relative standard deviation)"
                    ));
                }
            }
            Kind::Seed => {
                if !(0.0..=MAX_SEED).contains(&v) || v.fract() != 0.0 {
                    return Err(format!("{name}: {v} is not an integer in 0..2^53"));
                }
            }
        }
        Ok(())
    }

    /// Apply one value to the plant parameters (no-op for controller parameters).
    pub fn apply_plant(self, plant: &mut PlantParams, v: f64) {
        match self {
            Param::SpecimenMassScale => {
                for s in &mut plant.specimens {
                    s.plate_mass *= v;
                    s.cylinder_mass *= v;
                }
            }
            Param::BulkModulusScale => plant.oil.bulk_modulus *= v,
            Param::ValveGainSpread => plant.spreads.valve_gain = v,
            Param::TableValveGain => plant.spreads.table_valve_gain = v,
            Param::PilotTimeConstantSpread => plant.spreads.pilot_time_constant = v,
            Param::TablePilotTimeConstant => plant.spreads.table_pilot_time_constant = v,
            // Checked to be an integer in 0..2^53, so the cast is exact.
            Param::PlantSeed => plant.seed = v as u64,
            Param::SyncKScale => {}
        }
    }

    /// Apply one value to a variant's spec before it is resolved, `k` being the sync gain it
    /// resolves to without the sweep: `sync_k_scale` writes `k v` into the variant's `sync.k`.
    /// True when the spec changed (false for the plant parameters).
    pub fn apply_variant(self, variant: &mut VariantSpec, k: f64, v: f64) -> bool {
        if self == Param::SyncKScale {
            variant.sync.k = Some(k * v);
            return true;
        }
        false
    }
}

/// The `--help` text listing every parameter.
pub fn params_help() -> String {
    let mut s = String::from("Parameters (NAME of --param / --grid):\n");
    for p in Param::ALL {
        s += &format!("  {:<27} {}\n", p.name(), p.help());
    }
    s
}

/// A `--param NAME=LO:HI[:log]`: drawn uniformly (in log for `:log`) per random sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomParam {
    pub param: Param,
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

/// A `--grid NAME=V1,V2,...`: every value, crossed with every other grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridParam {
    pub param: Param,
    pub values: Vec<f64>,
}

fn split_name(arg: &str, form: &str) -> Result<(Param, String), String> {
    let (name, rest) = arg
        .split_once('=')
        .ok_or_else(|| format!("`{arg}`: expected {form}"))?;
    Ok((Param::from_name(name.trim())?, rest.trim().to_string()))
}

fn number(param: Param, text: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{}: `{text}` is not a number", param.name()))?;
    param.check(v)?;
    Ok(v)
}

/// Parse `NAME=LO:HI[:log]` (clap value parser).
pub fn parse_random(arg: &str) -> Result<RandomParam, String> {
    let (param, rest) = split_name(arg, "NAME=LO:HI or NAME=LO:HI:log")?;
    let parts: Vec<&str> = rest.split(':').collect();
    let log = match parts.as_slice() {
        [_, _] => false,
        [_, _, "log"] => true,
        _ => {
            return Err(format!("{}: `{rest}`: expected LO:HI or LO:HI:log", param.name()));
        }
    };
    let lo = number(param, parts[0])?;
    let hi = number(param, parts[1])?;
    if lo > hi {
        return Err(format!("{}: LO = {lo} is above HI = {hi}", param.name()));
    }
    if log {
        if param.kind() == Kind::Seed {
            return Err(format!("{}: a seed cannot be drawn in log", param.name()));
        }
        if lo <= 0.0 {
            return Err(format!("{}: a log range needs LO > 0 (got {lo})", param.name()));
        }
    }
    Ok(RandomParam { param, lo, hi, log })
}

/// Parse `NAME=V1,V2,...` (clap value parser).
pub fn parse_grid(arg: &str) -> Result<GridParam, String> {
    let (param, rest) = split_name(arg, "NAME=V1,V2,...")?;
    let values = rest
        .split(',')
        .map(|v| number(param, v))
        .collect::<Result<Vec<_>, _>>()?;
    if values.len() > MAX_GRID_VALUES {
        return Err(format!(
            "{}: {} values (at most {MAX_GRID_VALUES})",
            param.name(),
            values.len()
        ));
    }
    Ok(GridParam { param, values })
}

/// One swept parameter as written in the outputs.
#[derive(Debug, Clone, Serialize)]
pub struct ParamDoc {
    pub name: &'static str,
    /// `random` or `grid`.
    pub kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lo: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hi: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
    /// What the parameter edits, with its unit.
    pub description: &'static str,
}

/// The rows of a sweep: the full factorial of the grids, each point crossed with `draws`
/// random draws. Row `g * draws + j` takes grid point `g` and draw `j`; draw `j`'s random
/// values come from stream `j` of a ChaCha8 generator seeded with `seed`, and its plant seed is
/// `seed + j` (unless `plant_seed` is swept), so a row depends on nothing but its index.
#[derive(Debug, Clone)]
pub struct Space {
    pub random: Vec<RandomParam>,
    pub grid: Vec<GridParam>,
    /// Random draws per grid point.
    pub draws: usize,
    /// Seed of the draws and base of the plant seeds.
    pub seed: u64,
}

/// One row: its plant seed and the value of every swept parameter (in [`Space::params`] order).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub seed: u64,
    pub values: Vec<f64>,
}

impl Space {
    /// A space, checked: no parameter twice, the row count bounded.
    pub fn new(
        random: Vec<RandomParam>,
        grid: Vec<GridParam>,
        draws: usize,
        seed: u64,
    ) -> anyhow::Result<Self> {
        let space = Self {
            random,
            grid,
            draws,
            seed,
        };
        let params = space.params();
        for (k, p) in params.iter().enumerate() {
            if params[..k].contains(p) {
                bail!("parameter `{}` is given more than once", p.name());
            }
        }
        if draws == 0 {
            bail!("--samples must be at least 1");
        }
        if draws > MAX_ROWS {
            bail!("--samples {draws} is above the limit of {MAX_ROWS}");
        }
        match space.rows_checked() {
            Some(n) if n <= MAX_ROWS => Ok(space),
            _ => bail!(
                "the sweep has more than {MAX_ROWS} rows ({} grid points x {draws} samples)",
                space.grid_points_text()
            ),
        }
    }

    fn grid_points_text(&self) -> String {
        self.grid
            .iter()
            .map(|g| g.values.len().to_string())
            .collect::<Vec<_>>()
            .join(" x ")
    }

    fn rows_checked(&self) -> Option<usize> {
        self.grid
            .iter()
            .try_fold(self.draws, |acc, g| acc.checked_mul(g.values.len()))
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows_checked().unwrap_or(0)
    }

    /// Swept parameters: the grids, then the random ones.
    pub fn params(&self) -> Vec<Param> {
        self.grid
            .iter()
            .map(|g| g.param)
            .chain(self.random.iter().map(|r| r.param))
            .collect()
    }

    /// True when `p` is swept.
    pub fn sweeps(&self, p: Param) -> bool {
        self.params().contains(&p)
    }

    /// The parameters as written in the outputs.
    pub fn docs(&self) -> Vec<ParamDoc> {
        let grid = self.grid.iter().map(|g| ParamDoc {
            name: g.param.name(),
            kind: "grid",
            lo: None,
            hi: None,
            log: None,
            values: Some(g.values.clone()),
            description: g.param.help(),
        });
        let random = self.random.iter().map(|r| ParamDoc {
            name: r.param.name(),
            kind: "random",
            lo: Some(r.lo),
            hi: Some(r.hi),
            log: Some(r.log),
            values: None,
            description: r.param.help(),
        });
        grid.chain(random).collect()
    }

    /// Row `i` (grid point `i / draws`, draw `i % draws`).
    pub fn row(&self, i: usize) -> Row {
        let (mut g, j) = (i / self.draws, i % self.draws);
        // Mixed radix, the first --grid varying slowest.
        let mut grid_values = vec![0.0; self.grid.len()];
        for (k, gp) in self.grid.iter().enumerate().rev() {
            let n = gp.values.len().max(1);
            grid_values[k] = gp.values.get(g % n).copied().unwrap_or(0.0);
            g /= n;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(j as u64);
        let random_values = self.random.iter().map(|r| draw(&mut rng, r));
        let values: Vec<f64> = grid_values.into_iter().chain(random_values).collect();
        let seed = self
            .params()
            .iter()
            .zip(&values)
            .find(|(p, _)| **p == Param::PlantSeed)
            // An integer in 0..2^53 (checked on parsing).
            .map_or(self.seed.wrapping_add(j as u64), |(_, v)| *v as u64);
        Row { seed, values }
    }
}

/// One value of a random parameter.
fn draw(rng: &mut ChaCha8Rng, r: &RandomParam) -> f64 {
    if r.param.kind() == Kind::Seed {
        // Both ends are integers in 0..2^53 (checked on parsing).
        return rng.random_range(r.lo as u64..=r.hi as u64) as f64;
    }
    let u: f64 = rng.random();
    let v = if r.log {
        (r.lo.ln() + u * (r.hi.ln() - r.lo.ln())).exp()
    } else {
        r.lo + u * (r.hi - r.lo)
    };
    // Rounding of exp/ln must not leave the validated range.
    v.clamp(r.lo, r.hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_ranges_and_grids_and_names_bad_input() {
        let r = parse_random("bulk_modulus_scale=0.5:2:log").unwrap();
        assert_eq!(
            (r.param, r.lo, r.hi, r.log),
            (Param::BulkModulusScale, 0.5, 2.0, true)
        );
        let g = parse_grid("valve_gain_spread=0,0.05,0.1").unwrap();
        assert_eq!(g.values, [0.0, 0.05, 0.1]);
        let e = parse_random("bogus=1:2").unwrap_err();
        assert!(e.contains("bogus") && e.contains("specimen_mass_scale"), "{e}");
        assert!(
            parse_random("specimen_mass_scale=1.2:0.8")
                .unwrap_err()
                .contains("above")
        );
        assert!(parse_random("specimen_mass_scale=0:1").is_err());
        assert!(parse_random("specimen_mass_scale=nan:1").is_err());
        assert!(parse_random("valve_gain_spread=0:0.1:log").is_err());
        assert!(parse_random("valve_gain_spread=0:0.5").is_err());
        assert!(parse_random("plant_seed=1.5:3").is_err());
        assert!(parse_random("plant_seed=1:3:log").is_err());
        assert!(parse_random("specimen_mass_scale").is_err());
        assert!(parse_grid("sync_k_scale=1,,2").is_err());
    }

    #[test]
    fn rows_are_the_grid_crossed_with_reproducible_draws() {
        let space = Space::new(
            vec![parse_random("specimen_mass_scale=0.8:1.2").unwrap()],
            vec![parse_grid("sync_k_scale=0.5,1,2").unwrap()],
            4,
            7,
        )
        .unwrap();
        assert_eq!(space.rows(), 12);
        let rows: Vec<Row> = (0..12).map(|i| space.row(i)).collect();
        // Grid point g = i / 4, draw j = i % 4: the same draw (values and plant seed) at every
        // grid point.
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r.values[0], [0.5, 1.0, 2.0][i / 4]);
            assert_eq!(r.values[1], rows[i % 4].values[1]);
            assert_eq!(r.seed, 7 + (i % 4) as u64);
            assert!((0.8..=1.2).contains(&r.values[1]));
        }
        assert_ne!(rows[0].values[1], rows[1].values[1]);
        assert_eq!(space.row(5), rows[5]);
        assert!(Space::new(vec![], vec![], 100_001, 0).is_err());
        let twice = Space::new(
            vec![parse_random("sync_k_scale=1:2").unwrap()],
            vec![parse_grid("sync_k_scale=1").unwrap()],
            1,
            0,
        );
        assert!(twice.unwrap_err().to_string().contains("more than once"));
    }

    #[test]
    fn a_swept_plant_seed_replaces_the_default() {
        let space = Space::new(vec![parse_random("plant_seed=10:20").unwrap()], vec![], 50, 3).unwrap();
        for i in 0..50 {
            let r = space.row(i);
            assert!((10..=20).contains(&r.seed));
            assert_eq!(r.values[0], r.seed as f64);
        }
    }

    #[test]
    fn values_edit_the_plant_and_the_sync_law() {
        let mut p = PlantParams::default();
        let m0 = p.specimens[0].plate_mass + p.specimens[0].cylinder_mass;
        Param::SpecimenMassScale.apply_plant(&mut p, 1.1);
        Param::BulkModulusScale.apply_plant(&mut p, 0.9);
        Param::ValveGainSpread.apply_plant(&mut p, 0.05);
        Param::TableValveGain.apply_plant(&mut p, 0.1);
        Param::PlantSeed.apply_plant(&mut p, 42.0);
        assert!((p.specimens[0].plate_mass + p.specimens[0].cylinder_mass - 1.1 * m0).abs() < 1e-9);
        assert!((p.oil.bulk_modulus - 0.9 * 1.4e9).abs() < 1.0);
        assert_eq!(
            (p.spreads.valve_gain, p.spreads.table_valve_gain, p.seed),
            (0.05, 0.1, 42)
        );
        let text =
            "name = \"t\"\nduration_s = 1.0\n[[variant]]\nname = \"v\"\nsync = { law = \"asmc\", k = 8.6 }\n";
        let mut v = shaketable::experiment::scenario::ScenarioSpec::from_toml(text)
            .unwrap()
            .variants
            .remove(0);
        assert!(Param::SyncKScale.apply_variant(&mut v, 8.6, 2.0));
        assert_eq!(v.sync.k, Some(8.6 * 2.0));
        assert!(!Param::PlantSeed.apply_variant(&mut v, 8.6, 2.0));
    }
}
