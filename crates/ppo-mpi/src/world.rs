//! [`MpiWorld`]: [`Collective`] over MPI's world communicator (rsmpi), for `mpirun -n N ppo-mpi …`.
//!
//! MPI is initialised with `MPI_THREAD_SERIALIZED`, and every call is made under one lock, so the
//! trainer may call it from whichever thread runs the update. A process started without a launcher
//! (no `mpirun`, `srun` or PMI environment, [`ppo::collective::launched_by_mpi`]) does not initialise MPI
//! and trains alone.

use std::sync::Mutex;
use std::time::Instant;

use mpi::collective::SystemOperation;
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator, CommunicatorCollectives};

use ppo::collective::{Collective, Traffic};

/// Ends every rank of the job (`MPI_Abort` on the world communicator), from anywhere (a panic
/// hook).
pub fn abort_world(code: i32) -> ! {
    SimpleCommunicator::world().abort(code)
}

struct State {
    traffic: Traffic,
    f32_scratch: Vec<f32>,
    f64_scratch: Vec<f64>,
}

/// The world communicator of an initialised MPI environment. Dropping it finalises MPI.
pub struct MpiWorld {
    universe: Mutex<Option<Universe>>,
    state: Mutex<State>,
    rank: usize,
    size: usize,
}

impl MpiWorld {
    /// Initialises MPI (serialised threading). An error if MPI was already initialised or the
    /// library cannot give serialised threading.
    pub fn init() -> Result<MpiWorld, String> {
        let (universe, threading) = mpi::initialize_with_threading(mpi::Threading::Serialized)
            .ok_or_else(|| "MPI was already initialised in this process".to_owned())?;
        if threading < mpi::Threading::Serialized {
            return Err(format!(
                "the MPI library offers {threading:?} threading, mimic needs Serialized or better"
            ));
        }
        let world = universe.world();
        let (rank, size) = (world.rank() as usize, world.size() as usize);
        Ok(MpiWorld {
            universe: Mutex::new(Some(universe)),
            state: Mutex::new(State {
                traffic: Traffic::default(),
                f32_scratch: Vec::new(),
                f64_scratch: Vec::new(),
            }),
            rank,
            size,
        })
    }

    /// The name of this rank's host (`MPI_Get_processor_name`).
    #[must_use]
    pub fn processor_name(&self) -> String {
        let _guard = self.state.lock().expect("MPI lock");
        mpi::environment::processor_name().unwrap_or_else(|_| "?".into())
    }

    fn timed<T>(&self, bytes: usize, f: impl FnOnce(&mut State, &SimpleCommunicator) -> T) -> T {
        let mut state = self.state.lock().expect("MPI lock");
        let started = Instant::now();
        let out = f(&mut state, &SimpleCommunicator::world());
        let t = &mut state.traffic;
        t.seconds += started.elapsed().as_secs_f64();
        t.bytes += bytes as u64;
        t.calls += 1;
        out
    }
}

impl Drop for MpiWorld {
    fn drop(&mut self) {
        // MPI_Finalize, after every rank's last collective.
        if let Ok(mut u) = self.universe.lock() {
            drop(u.take());
        }
    }
}

impl Collective for MpiWorld {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn sum_f32(&self, values: &mut [f32]) {
        self.timed(4 * values.len(), |s, world| {
            s.f32_scratch.clear();
            s.f32_scratch.extend_from_slice(values);
            world.all_reduce_into(&s.f32_scratch[..], values, SystemOperation::sum());
        });
    }
    fn sum_f64(&self, values: &mut [f64]) {
        self.timed(8 * values.len(), |s, world| {
            s.f64_scratch.clear();
            s.f64_scratch.extend_from_slice(values);
            world.all_reduce_into(&s.f64_scratch[..], values, SystemOperation::sum());
        });
    }
    fn all_gather_u64(&self, local: &[u64]) -> Vec<u64> {
        self.timed(8 * local.len(), |_, world| {
            let mut all = vec![0_u64; local.len() * self.size];
            world.all_gather_into(local, &mut all[..]);
            all
        })
    }
    fn abort(&self, code: i32) -> ! {
        abort_world(code)
    }
    fn traffic(&self) -> Traffic {
        self.state.lock().expect("MPI lock").traffic
    }
}
