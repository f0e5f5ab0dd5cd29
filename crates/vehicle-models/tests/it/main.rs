//! vehicle-models' integration tests, one binary: each module is one area of the public API.
//!
//! The binary links `allocation-counter`'s counting global allocator (for [`allocations`]); it
//! counts per thread, so the other modules' tests running in parallel do not disturb its counts.

mod actuator_force;
mod allocations;
mod bounds_and_limits;
mod comfort_points;
mod constraints;
mod convergence;
mod freqresp;
mod gradient_accuracy;
mod hardware;
mod inerters;
mod input;
mod models;
mod paper;
mod plant;
mod road_input;
mod road_models;
