//! One test per validation error.
