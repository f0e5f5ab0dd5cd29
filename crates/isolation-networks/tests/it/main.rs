//! Integration tests of isolation-networks: closed forms, hand-written plants, the examples,
//! gradients against finite differences, and one test per validation error.

mod closed_forms;
mod common;
mod examples;
mod gradient;
mod nodes;
mod quarter_car;
mod validation;
