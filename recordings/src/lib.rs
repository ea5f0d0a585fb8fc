//! hmc-recordings
