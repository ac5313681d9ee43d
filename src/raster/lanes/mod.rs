//! The hand-written lane kernels: binning and setup eight at a time in AVX2 lanes, each the same
//! integer and float operations as the scalar stage in the same order, so every value is bit for bit the
//! scalar stage's. Only the stage that dispatches to a kernel (after the run-time check) calls it; a kernel
//! imports only the types it shares with its stage.

pub(super) mod bin8;
mod classify8;
pub(super) mod setup8;
