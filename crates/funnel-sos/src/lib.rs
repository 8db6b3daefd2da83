//! funnel-sos: sum-of-squares programs on Clarabel (bring-up).

// Clarabel's SDP support calls LAPACK; linking openblas-src with "system" uses Debian's OpenBLAS.
extern crate openblas_src;
