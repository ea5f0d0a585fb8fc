//! hmc-sim-server
