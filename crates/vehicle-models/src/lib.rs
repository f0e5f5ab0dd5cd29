//! # vehicle-models
//!
//! Linear vehicle models (section 2.1 of Zuo & Nayfeh 2003) and the assembly of the generalized
//! plant of eq. (14). SKELETON: filled in by the issue "vehicle-models".
#![deny(missing_docs)]
