//! # wearcore
//!
//! The allocation-free, `#![no_std]` core of **wearcore**, an engine that predicts how railway
//! wheel profiles wear (the KTH wear method and its fast, look-up-table variant).
//!
//! Everything here works in SI units (m, N, Pa, rad, s); millimetres appear only at the file and
//! command-line boundary (`wearcore-cli`). Frames, axes and sign conventions are written down
//! once in `docs/conventions.md`.
//!
//! Design rules that hold for every module:
//! - no heap: capacities are const generics with fallible constructors;
//! - no panics on input: every input-dependent failure is a small error enum;
//! - determinism: all non-basic float functions come from [`math`] (libm), loops run in a fixed
//!   order, so the host and a Cortex-M give bit-identical results.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod conicity;
pub mod contact;
pub mod estimator;
pub mod fastsim;
pub mod geometry;
pub mod halfspace;
pub mod hertz;
pub mod kalker;
pub mod lut;
pub mod math;
pub mod mbs;
pub mod measures;
pub mod profile;
pub mod spline;
pub mod standard;
pub mod state;
pub mod wear;
pub mod wearstep;
pub mod wheelset;
