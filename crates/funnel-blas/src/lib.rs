//! The system's OpenBLAS, linked for Clarabel's SDP support (its eigenvalue and Cholesky
//! routines call LAPACK). A crate whose code calls Clarabel names this crate with
//! `extern crate funnel_blas;`, so that the link line carries `-lopenblas`; it has no items.
//! The build script finds the library with pkg-config and says what to install when it cannot.
#![no_std]
