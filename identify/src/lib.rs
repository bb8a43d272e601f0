//! Diagnosis from measured frequency responses: what the simulation gets wrong, named.
//!
//! [`frf`] reads and writes response files, [`effects`] is the vocabulary of effects, and
//! [`diagnose`] fits them to the measured-over-model residual, keeping only what the data
//! support.

pub mod diagnose;
pub mod effects;
pub mod frf;
pub mod record;
