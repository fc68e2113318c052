//! `ppo-mpi`: mimic's PPO trainer as one rank of a data-parallel MPI job (`mpirun -n N ppo-mpi …`,
//! `docs/scale-out.md`). It is the `ppo` program ([`ppo::app`]) with its ranks from MPI's world
//! communicator ([`MpiWorld`], a [`ppo::collective::Collective`]) and two more signals that stop a
//! job with a checkpoint (SIGUSR1, which `mpirun` forwards, and SIGTERM).
//!
//! Everything here is behind the `mpi` feature (`cargo build --release -p ppo-mpi --features mpi`;
//! Open MPI's headers and libclang at build time): without it this crate is empty, so the workspace
//! builds and tests on a machine without MPI. Started without a launcher, `ppo-mpi` trains alone,
//! exactly as `ppo` does.
//!
//! Not for: the collective logic itself (gradient averaging, shared statistics, the digest check);
//! that is [`ppo::collective`] and the trainer, the same for every [`ppo::collective::Collective`].
#![deny(missing_docs)]

#[cfg(feature = "mpi")]
mod world;
#[cfg(feature = "mpi")]
pub use world::{MpiWorld, abort_world};
