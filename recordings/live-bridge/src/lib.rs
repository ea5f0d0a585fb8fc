//! hmc-live-bridge
