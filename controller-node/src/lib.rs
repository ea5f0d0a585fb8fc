//! hmc-controller-node
