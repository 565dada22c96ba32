//! gpucv's integration tests in one binary: built and linked once, and one GPU context (see
//! `crate::common::gpu`) shared by every test. Each module is one family or front end; the GPU tests
//! run on lavapipe where there is no GPU, and none is skipped. (The parser fuzzing, which
//! counts every allocation, is its own binary: tests/fuzz.rs.)

mod cluster;
mod common;

#[cfg(feature = "cli")]
mod calib;
mod cli;
mod derivative;
mod descriptors;
mod dis;
mod edges;
mod engine;
mod faults;
mod features;
mod fft;
mod filters;
mod flow;
mod formats;
mod frequency;
mod fundamental;
mod geometry;
mod hough;
mod matching;
mod opencv_refs;
mod pca;
mod pyramid;
mod shaders;
mod sift;
mod stereo;
mod stitch;
