//! Studies of the numerics (`[study.convergence]`, `[study.stability]`, `[num.stability]`):
//! what to run, what to measure on a finished run, how to fit orders and how to classify a case.
//! The library takes scenes and returns numbers; the clock and the files are the CLI's.
//!
//! ```
//! // the observed order of errors that halve with the step: 1
//! let fit = chalk::study::fit_order(&[0.4, 0.2, 0.1], &[4e-3, 2e-3, 1e-3]).unwrap();
//! assert!((fit.order - 1.0).abs() < 1e-12);
//! // Archard's law in a power fit: volume against load, exponent 1
//! let p = chalk::study::wear::power_fit(&[0.5, 1.0, 2.0], &[1e-9, 2e-9, 4e-9]).unwrap();
//! assert!((p.exponent - 1.0).abs() < 1e-12 && p.r2 > 0.999);
//! ```

pub mod convergence;
pub mod fracture;
pub mod line;
pub mod line_study;
mod metrics;
pub mod stability;
pub mod wear;

pub use convergence::{Fit, FitRow, Rung, dt_ladder, fit_order, rel_errors, resolution_ladder};
pub use metrics::{Metrics, StudyError, run_metrics};
pub use stability::{Case, CaseRow, Class, KE_RUNAWAY, KE_SLACK, classify, stability_cases};
