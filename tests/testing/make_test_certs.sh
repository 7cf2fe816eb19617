#!/usr/bin/env bash
# Test PKI for the TLS tests: a CA; a server certificate for localhost / 127.0.0.1; a
# client certificate; a client certificate that expired in 2021; a client certificate
# from another CA. Usage: make_test_certs.sh OUT_DIR (PEM files: ca.pem, server.pem,
# server.key, client.pem, client.key, expired.pem, expired.key, stranger.pem, stranger.key)
set -euo pipefail
out=$1
mkdir -p "$out"
cd "$out"
quiet() { "$@" > /dev/null 2>&1 || { echo "make_test_certs: $* failed" >&2; "$@"; exit 1; }; }
ca() {  # NAME: a self-signed CA
  quiet openssl req -x509 -newkey rsa:2048 -nodes -keyout "$1.key" -out "$1.pem" -days 30 \
    -subj "/CN=posetransfer test $1" -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign"
}
ca ca
ca other_ca
# `openssl ca` can date a certificate in the past (for the expired one).
mkdir -p db && : > db/index.txt && echo 1000 > db/serial
cat > db/ca.cnf <<CNF
[ca]
default_ca = test
[test]
database = db/index.txt
serial = db/serial
new_certs_dir = db
default_md = sha256
policy = anything
copy_extensions = copy
unique_subject = no
[anything]
commonName = supplied
CNF
issue() {  # NAME CA_NAME START END EXTENSIONS
  quiet openssl req -newkey rsa:2048 -nodes -keyout "$1.key" -out "$1.csr" -subj "/CN=$1" \
    -addext "$5"
  quiet openssl ca -batch -config db/ca.cnf -cert "$2.pem" -keyfile "$2.key" -in "$1.csr" \
    -out "$1.pem" -startdate "$3" -enddate "$4" -notext
}
now=$(date -u -d '-1 day' +%Y%m%d%H%M%SZ) later=$(date -u -d '+30 days' +%Y%m%d%H%M%SZ)
issue server ca "$now" "$later" "subjectAltName=DNS:localhost,IP:127.0.0.1"
issue client ca "$now" "$later" "extendedKeyUsage=clientAuth"
issue expired ca 20200101000000Z 20210101000000Z "extendedKeyUsage=clientAuth"
issue stranger other_ca "$now" "$later" "extendedKeyUsage=clientAuth"
rm -f ./*.csr
