//! Integration tests of the renderer core: one binary, one module per concern.

mod accel;
mod auto_photons;
mod bsdfs;
mod caustic;
mod chi2;
mod common;
mod component;
mod coverage;
mod decomp;
mod determinism;
mod furnace;
mod irrcache;
mod lights;
mod photon;
mod photon_io;
mod sunsky;
