//! One module per `driftlock` subcommand.

pub mod compare;
pub mod estimate;
pub mod list;
pub mod map;
pub mod merge;
pub mod plot;
pub mod run;
pub mod scan;
pub mod slurm;
pub mod terrain;
pub mod world_args;
