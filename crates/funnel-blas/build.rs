//! Finds the system's OpenBLAS with pkg-config and links it (pkg-config prints the
//! `cargo:rustc-link-lib` and `-search` lines).
//!
//! This is what `openblas-src` does with its `system` feature. That crate is not used because it
//! cannot be built without a TLS back end (its build helper downloads OpenBLAS sources, which a
//! system link never does), and that back end (rustls on aws-lc-sys) compiled C for about 80 s
//! of each clean build.

fn main() {
    if let Err(e) = pkg_config::Config::new().probe("openblas") {
        eprintln!(
            "funnelgen links OpenBLAS (BLAS and LAPACK, for Clarabel's SDP support), found by \
             pkg-config, and pkg-config did not find it. On Debian or Ubuntu: `apt-get install \
             libopenblas-dev pkg-config` (scripts/setup.sh does it); elsewhere, install OpenBLAS \
             and point PKG_CONFIG_PATH at the folder of its openblas.pc.\npkg-config said: {e}"
        );
        std::process::exit(1);
    }
}
