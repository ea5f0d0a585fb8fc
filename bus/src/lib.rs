//! hmc-bus
