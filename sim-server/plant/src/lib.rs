//! hmc-plant
