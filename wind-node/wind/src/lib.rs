//! hmc-wind
