//! hmc-studies
