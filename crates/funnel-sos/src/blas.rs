//! The BLAS thread count.
//!
//! The dense work in Clarabel's SDP path is on small blocks (Gram orders of tens; KKT blocks
//! of a few hundred), where OpenBLAS's worker threads cost more than they save, and on a
//! shared or oversubscribed machine they spin against each other: the pendulum synthesis
//! took 51.8 s wall-clock with OpenBLAS's default threads and 8.2 s single-threaded on a
//! loaded 2-core machine (8 s of CPU either way). So funnel-sos runs OpenBLAS on one thread
//! unless the user chose a count with `OPENBLAS_NUM_THREADS`.

use std::sync::Once;

extern "C" {
    // Exported by every OpenBLAS build (libopenblas). funnel-blas links the system's OpenBLAS
    // (Clarabel's SDP path needs LAPACK; see lib.rs).
    fn openblas_set_num_threads(n: std::os::raw::c_int);
}

static INIT: Once = Once::new();

/// Sets OpenBLAS to one thread, once per process, unless `OPENBLAS_NUM_THREADS` is set.
pub(crate) fn single_threaded_unless_configured() {
    INIT.call_once(|| {
        if std::env::var_os("OPENBLAS_NUM_THREADS").is_none() {
            // SAFETY: a plain setter of OpenBLAS's global thread count, called before any
            // solve of this process starts (call_once, from the solver constructor).
            unsafe { openblas_set_num_threads(1) };
        }
    });
}
