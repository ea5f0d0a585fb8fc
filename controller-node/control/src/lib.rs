//! hmc-control
