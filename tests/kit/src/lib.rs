//! Dev-only helpers shared by the tests of every crate of the workspace (a dev-dependency, never shipped):
//! loopback ports, the Python virtual environments of the tests that drive Python, the TLS rig's
//! certificates, the in-process closed loop the co-simulation tests compare against, and the stopping of
//! child processes.
//!
//! ```no_run
//! let port = hmc_test_kit::free_port(); // for `tcp/127.0.0.1:{port}`
//! let target = std::path::Path::new("target"); // in a test: the parent of env!("CARGO_TARGET_TMPDIR")
//! let py = hmc_test_kit::python::venv(target, &hmc_test_kit::python::ZENOH).expect("venv");
//! ```

pub mod closed_loop;
pub mod process;
pub mod python;
pub mod tls;

/// A TCP port on 127.0.0.1 that was free a moment ago (bound, then released), for `tcp/127.0.0.1:PORT`.
/// Only loopback: the tests never listen on or reach another address.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free TCP port on 127.0.0.1")
}

/// A UDP port on 127.0.0.1 that was free a moment ago, for a QUIC listener (`quic/127.0.0.1:PORT`).
pub fn free_udp_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .map(|a| a.port())
        .expect("a free UDP port on 127.0.0.1")
}

#[cfg(test)]
mod tests {
    #[test]
    fn free_ports_are_bindable_on_loopback() {
        let tcp = super::free_port();
        assert!(std::net::TcpListener::bind(("127.0.0.1", tcp)).is_ok(), "tcp {tcp}");
        let udp = super::free_udp_port();
        assert!(std::net::UdpSocket::bind(("127.0.0.1", udp)).is_ok(), "udp {udp}");
    }
}
