//! Regression tests, one file per bug: `issue_N_what_broke.rs`.

mod issue_2_checkpoint_json_floats_inexact;
mod issue_2_harness_rejected_hertz;
mod issue_2_implicit_solve_momentum_drift;
mod issue_2_state_ignores_shear_rate;
mod issue_31_resume_trusts_unchecked_files;
