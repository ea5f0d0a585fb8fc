//! Test certificates for the mutual-TLS / QUIC rigs (`configs/hil-tls/`), made in-process with rcgen
//! (ECDSA P-256 on ring, the version zenoh-link-quic already builds), so no test needs openssl.
//!
//! File names follow `configs/hil-tls/gen-certs.sh`: `ca.pem`, and `<name>.pem` + `<name>.key` per node.

use std::path::Path;

use rcgen::{
    BasicConstraints, CertificateParams, CertifiedIssuer, DistinguishedName, DnType, ExtendedKeyUsagePurpose, IsCa,
    KeyPair, KeyUsagePurpose,
};

/// Any failure of making or writing a certificate, with what was being made.
pub type Result<T> = std::result::Result<T, String>;

/// The rig's nodes: (file name, certificate CN, subject alternative names), as gen-certs.sh makes them.
pub const RIG: [(&str, &str, &[&str]); 4] = [
    ("sim-server", "hmc-sim-server", &["127.0.0.1", "localhost"]),
    ("controller", "hmc-controller", &["hmc-controller"]),
    ("wind", "hmc-wind", &["hmc-wind"]),
    ("recorder", "hmc-recorder", &["hmc-recorder"]),
];

/// A certificate authority that signs node certificates.
pub struct Ca {
    issuer: CertifiedIssuer<'static, KeyPair>,
}

impl Ca {
    /// A self-signed CA named `cn`.
    pub fn new(cn: &str) -> Result<Self> {
        let mut p = CertificateParams::new(Vec::<String>::new()).map_err(|e| format!("CA {cn}: {e}"))?;
        p.distinguished_name = DistinguishedName::new();
        p.distinguished_name.push(DnType::CommonName, cn);
        p.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
        p.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
        let key = KeyPair::generate().map_err(|e| format!("CA {cn} key: {e}"))?;
        let issuer = CertifiedIssuer::self_signed(p, key).map_err(|e| format!("CA {cn}: {e}"))?;
        Ok(Self { issuer })
    }

    /// The CA's certificate, PEM.
    pub fn pem(&self) -> String {
        self.issuer.pem()
    }

    /// A client-and-server certificate for `cn` with `sans`, signed by this CA: (certificate PEM, key PEM).
    pub fn leaf(&self, cn: &str, sans: &[&str]) -> Result<(String, String)> {
        let mut p = CertificateParams::new(sans.iter().map(|s| s.to_string()).collect::<Vec<_>>())
            .map_err(|e| format!("certificate {cn}: {e}"))?;
        p.distinguished_name = DistinguishedName::new();
        p.distinguished_name.push(DnType::CommonName, cn);
        p.is_ca = IsCa::ExplicitNoCa;
        p.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        p.extended_key_usages = vec![ExtendedKeyUsagePurpose::ServerAuth, ExtendedKeyUsagePurpose::ClientAuth];
        let key = KeyPair::generate().map_err(|e| format!("certificate {cn} key: {e}"))?;
        let cert = p.signed_by(&key, &self.issuer).map_err(|e| format!("certificate {cn}: {e}"))?;
        Ok((cert.pem(), key.serialize_pem()))
    }

    /// [`Ca::leaf`] written as `dir/<name>.pem` and `dir/<name>.key`.
    pub fn write_leaf(&self, dir: &Path, name: &str, cn: &str, sans: &[&str]) -> Result<()> {
        let (cert, key) = self.leaf(cn, sans)?;
        write(&dir.join(format!("{name}.pem")), &cert)?;
        write(&dir.join(format!("{name}.key")), &key)
    }
}

/// The rig's certificates in `dir` (created): `ca.pem` and the [`RIG`] pairs. Returns the CA, to sign more.
pub fn rig(dir: &Path) -> Result<Ca> {
    std::fs::create_dir_all(dir).map_err(|e| format!("create {}: {e}", dir.display()))?;
    let ca = Ca::new("hmc-cosim rig CA")?;
    write(&dir.join("ca.pem"), &ca.pem())?;
    for (name, cn, sans) in RIG {
        ca.write_leaf(dir, name, cn, sans)?;
    }
    Ok(ca)
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| format!("write {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_rig_has_a_ca_and_a_signed_pair_per_node() {
        let dir = std::env::temp_dir().join(format!("hmc-test-kit-tls-{}", std::process::id()));
        let ca = super::rig(&dir).expect("rig certificates");
        assert!(std::fs::read_to_string(dir.join("ca.pem")).unwrap().starts_with("-----BEGIN CERTIFICATE-----"));
        for (name, _, _) in super::RIG {
            let cert = std::fs::read_to_string(dir.join(format!("{name}.pem"))).unwrap();
            let key = std::fs::read_to_string(dir.join(format!("{name}.key"))).unwrap();
            assert!(cert.starts_with("-----BEGIN CERTIFICATE-----"), "{name}");
            assert!(key.starts_with("-----BEGIN PRIVATE KEY-----"), "{name}");
            assert_ne!(cert, ca.pem(), "{name} is not the CA");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
