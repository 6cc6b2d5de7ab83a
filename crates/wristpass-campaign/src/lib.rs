//! Evaluation campaign (paper Sec. IV).
pub mod campaign;
pub mod dls;
pub mod judge;
pub mod rest_end;
pub mod run;
#[cfg(test)]
mod run_reference;
pub mod tables;
pub mod testset;
pub mod tune;
