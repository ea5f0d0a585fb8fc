//! hmc-wind-node
