//! Gradients of J against central finite differences.
