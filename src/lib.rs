//! # evroute
//!
//! From airborne LIDAR and a road centerline to an electric vehicle design:
//! drape the centerline on the ground, cut the road into constant sections,
//! simulate the vehicle over them (the paper's model, eq. 9–59, integrated
//! exactly), and optimize the design with NSGA-II.
//!
//! Data flows one way: survey → profile → sections → simulation →
//! optimization → report. Each stage is a module with a typed input and output
//! and a file a person can open:
//!
//! * [`config`] — `pipeline.toml`, defaults, `--set` overrides;
//! * [`track`] — the section table (canonical and Appendix A forms);
//! * [`vehicle`] — the vehicle in SI units;
//! * [`sim`] — the simulator and its trace.
//!
//! Simulate the paper's track with the paper's car:
//!
//! ```no_run
//! use evroute::config::Config;
//! let config = Config::load("pipeline.toml".as_ref(), &[]).unwrap();
//! let out = evroute::sim::stage::run(&config, None).unwrap();
//! println!("t_final = {:.2} s, e_c = {:.3} kWh", out.summary.t_final_s, out.summary.e_c_kwh);
//! ```

#![deny(missing_docs, unsafe_code)]
#![warn(clippy::all)]
// `!(x > 0.0)` is used on purpose: it rejects NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod config;
pub mod error;
pub mod geom;
pub mod io;
pub mod opt;
pub mod pipeline;
pub mod report;
pub mod sim;
pub mod stats;
pub mod survey;
pub mod synth;
pub mod track;
pub mod validate;
pub mod vehicle;

pub use error::{Error, Result};
