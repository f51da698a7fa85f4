#!/usr/bin/env bash
# Make a private CA, the router's certificate and one client certificate per machine for
# the TLS listener of deploy/zenoh/router.json5. Usage:
#   deploy/zenoh/make_certs.sh ROUTER_HOSTNAME [CLIENT_NAME ...]   (default clients: pam-gpu pam-robot pam-dashboard)
# Writes deploy/zenoh/certs/{ca,router,<client>}.pem and *-key.pem. Keep the keys private.
set -euo pipefail
host=${1:?router hostname (the name clients connect to)}
shift || true
clients=("${@:-pam-gpu pam-robot pam-dashboard}")
out=${PAM_CERTS_DIR:-"$(dirname "$0")/certs"}
mkdir -p "$out"
cd "$out"
openssl req -x509 -newkey rsa:3072 -nodes -days 825 -subj "/CN=pam-ca" -keyout ca-key.pem -out ca.pem
sign() {  # name, subjectAltName
  openssl req -newkey rsa:3072 -nodes -subj "/CN=$1" -keyout "$1-key.pem" -out "$1.csr"
  openssl x509 -req -in "$1.csr" -CA ca.pem -CAkey ca-key.pem -CAcreateserial -days 825 \
    -extfile <(printf "subjectAltName=%s" "$2") -out "$1.pem"
  rm "$1.csr"
}
sign router "DNS:$host"
cp router.pem router.pem.tmp && mv router.pem.tmp router.pem
for c in ${clients[@]}; do sign "$c" "DNS:$c"; done
chmod 600 ./*-key.pem
echo "certificates in $out"
