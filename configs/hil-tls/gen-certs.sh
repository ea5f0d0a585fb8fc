#!/usr/bin/env bash
# Make the HIL rig's certificate authority and one certificate per node identity (docs/security.md).
#
#   configs/hil-tls/gen-certs.sh OUT_DIR [SERVER_ADDRESS ...]
#
# OUT_DIR gets ca.pem/ca.key (keep ca.key OFF the rig, e.g. on the engineer's laptop) and NAME.pem/NAME.key
# for sim-server, controller, wind, recorder, live-bridge and operator. The sim-server certificate carries
# 127.0.0.1, localhost and every SERVER_ADDRESS (IP or DNS name) as subject alternative names: clients
# verify the name they connect to against it. Copy to each host only ca.pem and its own pair, into
# /etc/hmc-cosim/certs/ (the path the configs name), readable by the node's user only.
#
# Keys are ECDSA P-256, certificates valid 365 days (renew before: the links close on expiry).
# Needs the openssl CLI. The test suite does not use this script: it makes its certificates with rcgen.
set -euo pipefail
out=${1:?usage: gen-certs.sh OUT_DIR [SERVER_ADDRESS ...]}
shift || true
mkdir -p "$out"
umask 077
days=365

openssl ecparam -name prime256v1 -genkey -noout -out "$out/ca.key.tmp"
openssl pkcs8 -topk8 -nocrypt -in "$out/ca.key.tmp" -out "$out/ca.key" && rm "$out/ca.key.tmp"
openssl req -x509 -new -key "$out/ca.key" -sha256 -days "$days" -subj "/CN=hmc-cosim rig CA" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" -out "$out/ca.pem"

# name  common-name       (the CN is the identity the ACL of sim-server.json5 checks)
issue() {
  local name=$1 cn=$2 san=$3
  openssl ecparam -name prime256v1 -genkey -noout -out "$out/$name.key.tmp"
  openssl pkcs8 -topk8 -nocrypt -in "$out/$name.key.tmp" -out "$out/$name.key" && rm "$out/$name.key.tmp"
  openssl req -new -key "$out/$name.key" -subj "/CN=$cn" -out "$out/$name.csr"
  printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature\nextendedKeyUsage=serverAuth,clientAuth\nsubjectAltName=%s\n' "$san" >"$out/$name.ext"
  openssl x509 -req -in "$out/$name.csr" -CA "$out/ca.pem" -CAkey "$out/ca.key" -CAcreateserial -days "$days" \
    -sha256 -extfile "$out/$name.ext" -out "$out/$name.pem"
  rm "$out/$name.csr" "$out/$name.ext"
}

server_san="IP:127.0.0.1,DNS:localhost"
for a in "$@"; do
  if [[ $a =~ ^[0-9.]+$ || $a == *:* ]]; then server_san+=",IP:$a"; else server_san+=",DNS:$a"; fi
done
issue sim-server hmc-sim-server "$server_san"
issue controller hmc-controller "DNS:hmc-controller"
issue wind hmc-wind "DNS:hmc-wind"
issue recorder hmc-recorder "DNS:hmc-recorder"
issue live-bridge hmc-live-bridge "DNS:hmc-live-bridge"
issue operator hmc-operator "DNS:hmc-operator"
rm -f "$out/ca.srl"
echo "certificates in $out: copy ca.pem and NAME.pem/NAME.key to each host's /etc/hmc-cosim/certs/"
