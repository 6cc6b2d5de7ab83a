//! The TOML trajectory format of `wristpass run` (documented in `docs/trajectory-format.md`): the serde
//! schema (`deny_unknown_fields` everywhere, every value spanned so that semantic errors can name the
//! line), the validation, and the [`RunSpec`] it builds (robot, bounds, SAS configuration, program).
//!
//! Every error is a one-line [`CliError::input`](crate::error::CliError::input) of the form
//! `FILE:LINE:COL: `field.path`: message`.
//!
//! Laid out by job: [`read`] reads the file (size cap, TOML parse, error locations), [`schema`] holds its
//! serde structs and physical ranges, [`build`] turns them into the core's objects.

use wristpass::trajectory::Program;

pub mod build;
pub mod read;
pub mod schema;

pub use build::{load, load_robot, Overrides, RunSpec, SegmentInfo};
pub use read::{read_capped, Source, MAX_FILE_BYTES};
pub use schema::{ranges, SegmentKind, TimeLawKind};

/// Most segments in one file (the capacity of the fixed-size [`Program`]).
pub const MAX_SEGMENTS: usize = 64;

/// Most samples in one run, counted as `Program::sample_count` counts them (t = 0 included): about 0.4 GB of
/// records in memory, a program just short of 2000 s at 2 ms (2000 s is one sample more).
pub const MAX_SAMPLES: usize = 1_000_000;

/// Longest `title` (characters): it goes into plot titles and the summary.
pub const MAX_TITLE_CHARS: usize = 200;

/// The fixed-capacity program of a run.
pub type RunProgram = Program<MAX_SEGMENTS>;
