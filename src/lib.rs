//! # evroute
//!
//! From airborne LIDAR and a road centerline to an electric vehicle design:
//! drape the centerline on the ground, cut the road into constant sections,
//! simulate the vehicle over them (the paper's model, eq. 9–59, integrated
//! exactly), and optimize the design with NSGA-II.
//!
//! Data flows one way: survey → profile → sections → simulation →
//! optimization → report. Each stage is a module with a typed input and output
//! and a file a person can open and edit:
//!
//! * [`config`] — `pipeline.toml`: every key, its default (the paper's case),
//!   `--set` overrides, range checks that name the key;
//! * [`survey`] — LAS/LAZ tiles and a centerline (GeoJSON, GPX, CSV) to a
//!   draped profile (`out/profile.csv`);
//! * [`road`] — the road relocated in the point cloud: the carriageway's
//!   axis, width and edges fitted to the ground points around a given
//!   centerline (`out/road.csv`, `out/road.geojson`);
//! * [`synth`] — a synthetic survey with known truth from a section table;
//! * [`track`] — the segmentation of a profile into straights and arcs
//!   (`out/sections.csv`), the section table in its canonical and Appendix A
//!   forms, and the Cramér–Rao bound of a digitized centerline
//!   ([`track::bound`]);
//! * [`validate`] — an extracted table scored against a reference, down to
//!   simulated time and energy;
//! * [`vehicle`] and [`sim`] — the vehicle in SI units and the simulator
//!   (`out/trace.csv`, `out/summary.json`);
//! * [`opt`] — a generic NSGA-II (problem, algorithm, termination and
//!   indicators apart) and the paper's chassis problem (`out/pareto.csv`,
//!   `out/design.toml`);
//! * [`report`] — `out/report.html` and its plots;
//! * [`calibrate`] — config keys fitted to a logged run's speed trace
//!   (`evroute calibrate`: `out/calibrated.toml`, `out/calibration.svg`);
//! * [`pipeline`] — every stage in order, each reused while its inputs are
//!   unchanged;
//! * [`error`], [`io`], [`geom`], [`stats`] — the one error enum, atomic
//!   writes, and the small geometry and order statistics the stages share.
//!
//! Simulate the paper's track (Table A1, shipped as `data/appendix_a.csv`)
//! with the paper's car:
//!
//! ```
//! use evroute::config::Config;
//! use evroute::sim::{simulate, Options};
//! use evroute::track::{Finish, SectionTable, Track};
//! use evroute::vehicle::Vehicle;
//!
//! let config = Config::default();
//! let finish = Finish { x_m: config.track.finish_m, z_m: config.track.finish_z_m };
//! let table = SectionTable::read("data/appendix_a.csv".as_ref(), finish)?.table;
//! assert_eq!(table.sections.len(), 107);
//! let track = Track::from_table(&table, &config.track);
//! let out = simulate(&track, &Vehicle::from_config(&config), &Options::from_config(&config))?;
//! // 5.3 km of hill climb: about three minutes, a few kWh.
//! assert!(out.t_final_s > 150.0 && out.t_final_s < 250.0);
//! let e_c_kwh = out.e_c_j / 3.6e6;
//! assert!(e_c_kwh > 1.0 && e_c_kwh < 6.0);
//! # Ok::<(), evroute::Error>(())
//! ```
//!
//! Cut a profile into sections (here 100 m straight, 80 m of R = 100 m to the
//! left, 100 m straight, stations every 2 m as `evroute ingest` writes them):
//!
//! ```
//! use evroute::config::Config;
//! use evroute::track::segment::{segment_profile, ProfilePoint, SegmentSettings};
//!
//! let r = 100.0_f64;
//! let station = |s: f64| {
//!     let (x, y) = if s <= 100.0 {
//!         (s, 0.0)
//!     } else if s <= 180.0 {
//!         let a = (s - 100.0) / r;
//!         (100.0 + r * a.sin(), r * (1.0 - a.cos()))
//!     } else {
//!         let a = 0.8_f64;
//!         let (x0, y0) = (100.0 + r * a.sin(), r * (1.0 - a.cos()));
//!         (x0 + (s - 180.0) * a.cos(), y0 + (s - 180.0) * a.sin())
//!     };
//!     ProfilePoint { s, x, y, z: 0.02 * s, chord_sag_m2: 0.0 }
//! };
//! let profile: Vec<ProfilePoint> = (0..=140).map(|i| station(2.0 * i as f64)).collect();
//! let settings = SegmentSettings::from_config(&Config::default().sections);
//! let pieces = segment_profile(&profile, &settings).pieces;
//! assert_eq!(pieces.len(), 3);
//! assert!((1.0 / pieces[1].curvature_per_m - 100.0).abs() < 0.1);
//! assert!((pieces[1].start_m - 100.0).abs() < 0.5 && (pieces[1].end_m - 180.0).abs() < 0.5);
//! ```
//!
//! Run NSGA-II on a test problem (the chassis problem is the same call with
//! [`opt::chassis`]'s problem):
//!
//! ```
//! use evroute::opt::benchmarks::{Benchmark, TestProblem};
//! use evroute::opt::nsga2::{run, Settings};
//!
//! let result = run(&TestProblem::standard(Benchmark::Zdt1), &Settings::nsga2(40, 60, 7), |_, _| {});
//! assert!(result.front().len() > 10);
//! ```
//!
//! The whole pipeline, as `evroute run` does it (reads `pipeline.toml`, writes
//! `out/`):
//!
//! ```no_run
//! use evroute::config::Config;
//! let config = Config::load("pipeline.toml".as_ref(), &[])?;
//! for line in evroute::pipeline::run(&config, false, &mut evroute::pipeline::Quiet)? {
//!     println!("{} {}", line.stage, line.summary);
//! }
//! # Ok::<(), evroute::Error>(())
//! ```

#![deny(missing_docs, unsafe_code)]
#![warn(clippy::all)]
// `!(x > 0.0)` is used on purpose: it rejects NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod alignment;
pub mod calibrate;
pub mod config;
pub mod error;
pub mod geom;
pub mod io;
pub mod opt;
pub mod pipeline;
pub mod report;
pub mod road;
pub mod sim;
pub mod stats;
pub mod survey;
pub mod synth;
pub mod track;
pub mod validate;
pub mod vehicle;

pub use error::{Error, Result};
