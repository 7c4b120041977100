//! `pipeline.toml`: the schema, its defaults (the paper's case) and loading.
//!
//! Every key of DESIGN.md is here; unknown keys are errors that name the key
//! (serde's `deny_unknown_fields`), and [`Config::validate`] checks ranges.
//! Overrides given as `--set key=value` are applied to the TOML tree before it
//! is typed (see [`overrides`]), so they are checked exactly like the file.
//!
//! Defaults reproduce the paper's case study: Table 1 (vehicle), Table 2
//! (motor), eq. 60 (design vector), β = 128 Wh/kg, t_ref = 168.5 s, braking
//! 13 m/s² from telemetry, standing start, no comfort limits. What the paper
//! leaves out (μ, h, f_r, γ, ρ, efficiencies) has documented defaults; see
//! docs/MODEL.md for each source.

pub mod overrides;
mod validate;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The whole pipeline configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// `[project]`
    pub project: ProjectConfig,
    /// `[synth]`
    pub synth: SynthConfig,
    /// `[survey]`
    pub survey: SurveyConfig,
    /// `[centerline]`
    pub centerline: CenterlineConfig,
    /// `[sections]`
    pub sections: SectionsConfig,
    /// `[track]`
    pub track: TrackConfig,
    /// `[vehicle]`
    pub vehicle: VehicleConfig,
    /// `[powertrain]`
    pub powertrain: PowertrainConfig,
    /// `[battery]`
    pub battery: BatteryConfig,
    /// `[driving]`
    pub driving: DrivingConfig,
    /// `[simulation]`
    pub simulation: SimulationConfig,
    /// `[optimization]`
    pub optimization: OptimizationConfig,
    /// `[report]`
    pub report: ReportConfig,
}

/// `[project]`: naming and where outputs go.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProjectConfig {
    /// A name for the run, shown in the report.
    pub name: String,
    /// Directory for every output file.
    pub out_dir: PathBuf,
}

impl Default for ProjectConfig {
    fn default() -> Self {
        Self {
            name: "evroute".into(),
            out_dir: "out".into(),
        }
    }
}

/// `[synth]`: the synthetic survey generator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SynthConfig {
    /// The truth section table the survey is built from.
    pub sections: PathBuf,
    /// Seed of every random draw of the generator.
    pub seed: u64,
    /// Airborne LIDAR point density (points per m²); the paper's PNOA: 0.5.
    pub density_pts_m2: f64,
    /// Gaussian z noise σ (m); the paper's RMSE(z) < 0.20 m.
    pub z_noise_m: f64,
    /// Lateral noise σ of the digitized centerline vertices (m).
    pub centerline_noise_m: f64,
    /// Half width of the generated corridor around the axis (m).
    pub corridor_half_width_m: f64,
    /// Where tiles, centerline and truth files are written.
    pub out_dir: PathBuf,
}

impl Default for SynthConfig {
    fn default() -> Self {
        Self {
            sections: "data/appendix_a.csv".into(),
            seed: 20_260_612,
            density_pts_m2: 0.5,
            z_noise_m: 0.20,
            centerline_noise_m: 0.3,
            corridor_half_width_m: 60.0,
            out_dir: "data/survey".into(),
        }
    }
}

/// `[survey]`: the point clouds to ingest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurveyConfig {
    /// Paths or globs of LAS/LAZ tiles.
    pub point_clouds: Vec<String>,
    /// `"auto"` (from the files' VLRs) or an EPSG code such as `"EPSG:25830"`.
    pub crs: String,
    /// ASPRS classes taken as ground.
    pub ground_classes: Vec<u8>,
    /// Points farther than this from the centerline are dropped (m).
    pub corridor_half_width_m: f64,
    /// First search radius of the drape around each station (m).
    pub search_radius_m: f64,
    /// Fewest ground points for a station's plane fit.
    pub min_points_per_station: usize,
    /// Largest share of stations that may lack ground data before ingest fails.
    pub max_uncovered_fraction: f64,
    /// Cell of the lowest-in-cell ground filter for unclassified clouds (m).
    pub ground_filter_cell_m: f64,
    /// Steepest terrain slope the ground filter accepts between cells (dz/dx).
    pub ground_filter_max_slope: f64,
}

impl Default for SurveyConfig {
    fn default() -> Self {
        Self {
            point_clouds: vec!["data/survey/*.laz".into()],
            crs: "auto".into(),
            ground_classes: vec![2],
            corridor_half_width_m: 15.0,
            search_radius_m: 3.0,
            min_points_per_station: 6,
            max_uncovered_fraction: 0.2,
            ground_filter_cell_m: 2.0,
            ground_filter_max_slope: 1.0,
        }
    }
}

/// `[centerline]`: the road axis to drape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CenterlineConfig {
    /// GeoJSON, GPX or CSV file.
    pub path: PathBuf,
    /// `"auto"` (GeoJSON/GPX are WGS84 by specification) or an EPSG code.
    pub crs: String,
    /// Spacing of the resampled stations along the arc length (m).
    pub station_spacing_m: f64,
    /// How stations between two vertices are placed.
    pub interpolation: Interpolation,
}

/// How the stations between two digitized vertices are placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    /// On the straight chords between vertices (the polyline as drawn);
    /// profile.csv then gives each station's chord sag coefficient and the
    /// segmentation's final fit expects the station that far inside a curve.
    Linear,
    /// On a centripetal Catmull–Rom spline through the vertices, which
    /// follows a curve instead of cutting inside it, but rings a little
    /// where a curve meets a straight.
    Spline,
}

impl Default for CenterlineConfig {
    fn default() -> Self {
        Self {
            path: "data/survey/centerline.geojson".into(),
            crs: "auto".into(),
            station_spacing_m: 2.0,
            interpolation: Interpolation::Linear,
        }
    }
}

/// `[sections]`: segmentation of the draped profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SectionsConfig {
    /// Reference table for `validate`.
    pub reference: PathBuf,
    /// Shortest section the segmentation may produce (m).
    pub min_length_m: f64,
    /// Longest piece the breakpoint search considers (m); longer ones come
    /// out as several pieces, joined when they are straights.
    pub max_length_m: f64,
    /// Cost of one more section, in units of one station's noise variance.
    pub section_penalty: f64,
    /// Extra cost of a curve over a straight, same units.
    pub curve_penalty: f64,
    /// How far a boundary may move from its breakpoint to the junction of
    /// the fitted neighbours (m).
    pub junction_search_m: f64,
    /// Curvature below which a fitted arc is a straight (1/m).
    pub straight_curvature_per_m: f64,
    /// Split a section where one chord misfits the profile by more than this (m); 0 = never.
    pub grade_break_tolerance_m: f64,
    /// What the sections' chainages measure: the fitted axis (default) or
    /// the profile's stations as ingested.
    pub chainage: Chainage,
    /// Grip and posted speed over chainage ranges of the extracted sections
    /// (sections are cut at the range ends); elsewhere the `[track]`
    /// defaults apply. Later ranges win where they overlap.
    pub ranges: Vec<SectionRange>,
}

/// What the chainage of an extracted section measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Chainage {
    /// Arc length along the fitted chain of straights and arcs: the road's
    /// length, whatever the digitizing noise.
    Axis,
    /// profile.csv's `s_m`, the length of the digitized polyline, which
    /// zig-zag noise lengthens (≈ σ²/vertex spacing per vertex) and chords
    /// shorten on curves.
    Profile,
}

/// `[[sections.ranges]]`: attributes of the extracted sections over a chainage range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionRange {
    /// Start chainage (m).
    pub from_m: f64,
    /// End chainage (m).
    pub to_m: f64,
    /// Longitudinal friction coefficient.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_x: Option<f64>,
    /// Lateral friction coefficient.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_y: Option<f64>,
    /// Posted speed (km/h).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v_posted_kmh: Option<f64>,
}

impl Default for SectionsConfig {
    fn default() -> Self {
        Self {
            reference: "data/appendix_a.csv".into(),
            min_length_m: 4.0,
            max_length_m: 400.0,
            section_penalty: 30.0,
            curve_penalty: 20.0,
            junction_search_m: 15.0,
            straight_curvature_per_m: 1.0 / 2000.0,
            grade_break_tolerance_m: 0.5,
            chainage: Chainage::Axis,
            ranges: Vec::new(),
        }
    }
}

/// `[track]`: the section table to simulate and its defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackConfig {
    /// Section table (canonical or Appendix A form) simulated by `simulate`.
    pub sections: PathBuf,
    /// Longitudinal friction coefficient for sections that give none.
    pub mu_x: f64,
    /// Lateral friction coefficient for sections that give none.
    pub mu_y: f64,
    /// Posted speed for sections that give none (km/h); `inf` = no limit.
    pub v_posted_kmh: f64,
    /// End of the last section of an Appendix A form table (m).
    pub finish_m: f64,
    /// Elevation at `finish_m` (m).
    pub finish_z_m: f64,
}

impl Default for TrackConfig {
    fn default() -> Self {
        Self {
            sections: "data/appendix_a.csv".into(),
            mu_x: 1.5,
            mu_y: 1.5,
            v_posted_kmh: f64::INFINITY,
            finish_m: 5275.0,
            finish_z_m: 359.0,
        }
    }
}

/// Which axle(s) the motor drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Drive {
    /// Rear-wheel drive (the paper's car).
    Rear,
    /// Front-wheel drive.
    Front,
    /// All-wheel drive with an ideal torque split.
    All,
}

/// `[vehicle]`: chassis parameters (paper eq. 8, Table 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleConfig {
    /// m_v, vehicle mass without the battery (kg).
    pub mass_kg: f64,
    /// r_w, effective wheel radius (m).
    pub wheel_radius_m: f64,
    /// L, wheelbase (m).
    pub wheelbase_m: f64,
    /// l1, distance from the front axle to the centre of gravity (m).
    pub cg_to_front_axle_m: f64,
    /// h, height of the centre of gravity (m).
    pub cg_height_m: f64,
    /// A_f, frontal area (m²).
    pub frontal_area_m2: f64,
    /// C_x, aerodynamic drag coefficient.
    pub drag_coefficient: f64,
    /// f_r, rolling resistance coefficient.
    pub rolling_resistance: f64,
    /// γ, mass factor for rotating inertia (≥ 1).
    pub mass_factor: f64,
    /// Driven axle(s).
    pub drive: Drive,
    /// ρ, air density (kg/m³).
    pub air_density_kg_m3: f64,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            mass_kg: 475.0,
            wheel_radius_m: 0.264,
            wheelbase_m: 2.5,
            cg_to_front_axle_m: 1.431,
            cg_height_m: 0.35,
            frontal_area_m2: 1.21,
            drag_coefficient: 0.3,
            rolling_resistance: 0.015,
            mass_factor: 1.05,
            drive: Drive::Rear,
            air_density_kg_m3: 1.225,
        }
    }
}

/// `[powertrain]`: motor and transmission (Table 2, eq. 17–29).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PowertrainConfig {
    /// p_max (kW).
    pub max_power_kw: f64,
    /// T_max (N m).
    pub max_torque_nm: f64,
    /// n_max (rpm).
    pub max_speed_rpm: f64,
    /// i_t, transmission ratio.
    pub gear_ratio: f64,
    /// η_m, constant motor (and inverter) efficiency.
    pub motor_efficiency: f64,
    /// Optional eq. 29 map: the nine p_ij, row-major p00 p01 p02 p10 … p22,
    /// with T in N m and n in rad/s, giving battery power in W.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub power_map_pij: Option<Vec<f64>>,
}

impl Default for PowertrainConfig {
    fn default() -> Self {
        Self {
            max_power_kw: 120.0,
            max_torque_nm: 350.0,
            max_speed_rpm: 12_000.0,
            gear_ratio: 4.011,
            motor_efficiency: 0.92,
            power_map_pij: None,
        }
    }
}

/// `[battery]`: the pack (eq. 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BatteryConfig {
    /// m_b, battery pack mass (kg).
    pub mass_kg: f64,
    /// β, pack energy density (Wh/kg).
    pub energy_density_wh_per_kg: f64,
    /// Share of the stored energy that may be used (constrained formulation).
    pub usable_fraction: f64,
    /// η_bat, battery discharge efficiency (eq. 27).
    pub discharge_efficiency: f64,
    /// Share of braking work returned to the battery (0 = no regeneration, the paper).
    pub regen_efficiency: f64,
}

impl Default for BatteryConfig {
    fn default() -> Self {
        Self {
            mass_kg: 35.12,
            energy_density_wh_per_kg: 128.0,
            usable_fraction: 0.9,
            discharge_efficiency: 0.95,
            regen_efficiency: 0.0,
        }
    }
}

/// `[driving]`: the driver and the service constraints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrivingConfig {
    /// Speed at the start line (km/h).
    pub initial_speed_kmh: f64,
    /// Largest braking deceleration (m/s², positive); telemetry: 13.
    pub max_braking_decel_ms2: f64,
    /// η_b, braking efficiency (eq. 40).
    pub braking_efficiency: f64,
    /// a_x, longitudinal comfort limit (m/s²), for traction and braking (eq. 16, 42).
    pub max_long_accel_ms2: f64,
    /// a_y_pc, lateral comfort limit (m/s², eq. 48).
    pub max_lat_accel_ms2: f64,
    /// t_ref, the reference time (s).
    pub reference_time_s: f64,
}

impl Default for DrivingConfig {
    fn default() -> Self {
        Self {
            initial_speed_kmh: 0.0,
            max_braking_decel_ms2: 13.0,
            braking_efficiency: 0.95,
            max_long_accel_ms2: 60.0,
            max_lat_accel_ms2: 60.0,
            reference_time_s: 168.5,
        }
    }
}

/// How braking for the next sections is planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BrakingRule {
    /// Look ahead over all following sections so that eq. 51 holds at every boundary.
    Lookahead,
    /// The paper's literal rule (eq. 52): brake only for the next section.
    Paper,
}

/// Curve resistance model (the paper's ref. 27).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CurveResistance {
    /// No curve resistance.
    Off,
    /// R_c = F_y² / C_α with C_α = cornering_stiffness_per_load · m g.
    Tyre,
}

/// Which integrator evaluates each phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Closed forms where they exist, Gauss–Legendre quadrature elsewhere.
    Exact,
    /// Gauss–Legendre quadrature everywhere (a cross-check of the closed forms).
    Quadrature,
}

/// `[simulation]`: model options and numerical resolution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationConfig {
    /// `"lookahead"` or `"paper"`.
    pub braking_rule: BrakingRule,
    /// `"off"` or `"tyre"`.
    pub curve_resistance: CurveResistance,
    /// Cornering stiffness per unit vertical load, C_α / (m g) (1/rad).
    pub cornering_stiffness_per_load: f64,
    /// `"exact"` or `"quadrature"`.
    pub integrator: Integrator,
    /// Gauss–Legendre panels per speed band (quadrature resolution).
    pub quadrature_panels: usize,
    /// Relative tolerance of the root finders (switching points).
    pub root_tolerance: f64,
    /// Spacing of the rows of out/trace.csv (m); phase ends are always included.
    pub trace_step_m: f64,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self {
            braking_rule: BrakingRule::Lookahead,
            curve_resistance: CurveResistance::Off,
            cornering_stiffness_per_load: 15.0,
            integrator: Integrator::Exact,
            quadrature_panels: 4,
            root_tolerance: 1e-9,
            trace_step_m: 1.0,
        }
    }
}

/// Objectives of the design problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Formulation {
    /// The paper: minimize ε_t, ε_e and e_c (eq. 1–4).
    Paper,
    /// t_final ≤ t_ref and usable energy ≥ e_c; minimize e_c and m_b.
    Constrained,
}

/// Algorithm settings profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// Deb's NSGA-II with SBX and polynomial mutation.
    Nsga2,
    /// MATLAB gamultiobj's operators and settings.
    Gamultiobj,
}

/// Weights of eq. 4.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// k_t, weight of the time error.
    pub k_t: f64,
    /// k_e, weight of the energy error.
    pub k_e: f64,
    /// k_c, weight of the consumed energy.
    pub k_c: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            k_t: 1.0,
            k_e: 1.0,
            k_c: 1.0,
        }
    }
}

/// `[optimization]`: the design problem and NSGA-II.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimizationConfig {
    /// Design variables: dotted config key → [lower, upper].
    pub variables: BTreeMap<String, [f64; 2]>,
    /// `"paper"` or `"constrained"`.
    pub formulation: Formulation,
    /// `"nsga2"` or `"gamultiobj"`.
    pub profile: Profile,
    /// Population size.
    pub population: usize,
    /// Generation limit.
    pub max_generations: usize,
    /// Stop after this many generations without progress.
    pub stall_generations: usize,
    /// Progress tolerance of the stall rule.
    pub function_tolerance: f64,
    /// Seed of every random draw.
    pub seed: u64,
    /// Eq. 4 weights for the pick from the final front.
    pub weights: Weights,
}

impl Default for OptimizationConfig {
    fn default() -> Self {
        let mut variables = BTreeMap::new();
        variables.insert("battery.mass_kg".to_string(), [5.0, 100.0]);
        variables.insert("powertrain.gear_ratio".to_string(), [1.0, 10.0]);
        Self {
            variables,
            formulation: Formulation::Paper,
            profile: Profile::Gamultiobj,
            population: 30,
            max_generations: 400,
            stall_generations: 100,
            function_tolerance: 1e-4,
            seed: 42,
            weights: Weights::default(),
        }
    }
}

/// `[report]`: what to draw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReportConfig {
    /// Chainage range of the Fig. 9 style plot (m).
    pub detail_length_m: f64,
    /// Write the plots as separate .svg files too.
    pub svg_files: bool,
}

impl Default for ReportConfig {
    fn default() -> Self {
        Self {
            detail_length_m: 1000.0,
            svg_files: true,
        }
    }
}

impl Config {
    /// Parses TOML text, applies `--set` overrides and validates.
    ///
    /// `origin` names the source in error messages.
    pub fn from_toml_str(text: &str, origin: &Path, sets: &[String]) -> Result<Self> {
        let mut tree: toml::Table = toml::from_str(text).map_err(|e| Error::ConfigParse {
            path: origin.to_path_buf(),
            message: e.to_string(),
        })?;
        for spec in sets {
            overrides::apply(&mut tree, spec)?;
        }
        let known = match toml::Value::try_from(Config::default()) {
            Ok(toml::Value::Table(t)) => t,
            _ => toml::Table::new(),
        };
        overrides::check_keys(&mut tree, &known)?;
        let config: Config =
            Config::deserialize(toml::Value::Table(tree)).map_err(|e| Error::ConfigParse {
                path: origin.to_path_buf(),
                message: format!("{} (after --set overrides, if any)", e.message()),
            })?;
        config.validate()?;
        Ok(config)
    }

    /// Reads `path`, applies `sets` and validates. Relative paths inside the
    /// config stay relative to the working directory.
    pub fn load(path: &Path, sets: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                Error::ConfigParse {
                    path: path.to_path_buf(),
                    message: format!(
                        "no such file in {}: run evroute from the directory that holds it (the project's has the default pipeline.toml), or pass --config PATH",
                        std::env::current_dir()
                            .map(|d| d.display().to_string())
                            .unwrap_or_else(|_| "the working directory".into())
                    ),
                }
            } else {
                Error::io(path, e)
            }
        })?;
        Self::from_toml_str(&text, path, sets)
    }

    /// The config as TOML text (every key, defaults included).
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# could not serialize: {e}\n"))
    }
}

impl Config {
    /// The numeric keys of `[vehicle]`, `[powertrain]` and `[battery]` that
    /// can be design variables.
    pub const DESIGN_KEYS: &'static [&'static str] = &[
        "vehicle.mass_kg",
        "vehicle.wheel_radius_m",
        "vehicle.wheelbase_m",
        "vehicle.cg_to_front_axle_m",
        "vehicle.cg_height_m",
        "vehicle.frontal_area_m2",
        "vehicle.drag_coefficient",
        "vehicle.rolling_resistance",
        "vehicle.mass_factor",
        "vehicle.air_density_kg_m3",
        "powertrain.max_power_kw",
        "powertrain.max_torque_nm",
        "powertrain.max_speed_rpm",
        "powertrain.gear_ratio",
        "powertrain.motor_efficiency",
        "battery.mass_kg",
        "battery.energy_density_wh_per_kg",
        "battery.usable_fraction",
        "battery.discharge_efficiency",
        "battery.regen_efficiency",
    ];

    /// A mutable reference to a design key's value (see [`Config::DESIGN_KEYS`]).
    pub fn design_value_mut(&mut self, key: &str) -> Option<&mut f64> {
        let v = &mut self.vehicle;
        let p = &mut self.powertrain;
        let b = &mut self.battery;
        Some(match key {
            "vehicle.mass_kg" => &mut v.mass_kg,
            "vehicle.wheel_radius_m" => &mut v.wheel_radius_m,
            "vehicle.wheelbase_m" => &mut v.wheelbase_m,
            "vehicle.cg_to_front_axle_m" => &mut v.cg_to_front_axle_m,
            "vehicle.cg_height_m" => &mut v.cg_height_m,
            "vehicle.frontal_area_m2" => &mut v.frontal_area_m2,
            "vehicle.drag_coefficient" => &mut v.drag_coefficient,
            "vehicle.rolling_resistance" => &mut v.rolling_resistance,
            "vehicle.mass_factor" => &mut v.mass_factor,
            "vehicle.air_density_kg_m3" => &mut v.air_density_kg_m3,
            "powertrain.max_power_kw" => &mut p.max_power_kw,
            "powertrain.max_torque_nm" => &mut p.max_torque_nm,
            "powertrain.max_speed_rpm" => &mut p.max_speed_rpm,
            "powertrain.gear_ratio" => &mut p.gear_ratio,
            "powertrain.motor_efficiency" => &mut p.motor_efficiency,
            "battery.mass_kg" => &mut b.mass_kg,
            "battery.energy_density_wh_per_kg" => &mut b.energy_density_wh_per_kg,
            "battery.usable_fraction" => &mut b.usable_fraction,
            "battery.discharge_efficiency" => &mut b.discharge_efficiency,
            "battery.regen_efficiency" => &mut b.regen_efficiency,
            _ => return None,
        })
    }
}
