#!/usr/bin/env bash
# Makes the secrets of a secure fleet on ONE machine, for tests and trials:
# a test certificate authority, a certificate for the router (127.0.0.1 and
# localhost), one client certificate per role, a random password per user,
# the router's password dictionary and one credentials file per user.
# Nothing here is committed: the output folder holds private keys.
#
#   bash broker-config/secure/make-certs.sh OUT_DIR [SITE/ROBOT ...]
#
# With no robots it makes the main job's four (cafeteria/pepper-1,
# reception/pepper-1, common-room/pepper-1, lab/replay-1). It writes:
#   ca.pem ca.key                    the test CA (keep ca.key off the fleet)
#   router.pem router.key            the router's certificate (SAN 127.0.0.1, localhost)
#   site-router.pem site-router.key  a site router's certificate, for mutual TLS to the central one
#   actor|replay|learner|monitor.pem/.key   client certificates (CN = role)
#   users.txt                        the router's dictionary, `user:password` per line
#   credentials/USER                 one `user:password` file per user (HRI_ZENOH_CREDENTIALS):
#                                    replay, learner, monitor, actor-SITE-ROBOT, robot-SITE-ROBOT
#                                    (the robot's driver), site-router-SITE
# Every key and password file is mode 600. A real deployment uses its own CA
# and hands each machine only its own key, certificate and credentials.
set -euo pipefail

if [ $# -lt 1 ]; then
  sed -n '2,20p' "$0" >&2
  exit 2
fi
OUT="$1"
shift
ROBOTS=("$@")
[ ${#ROBOTS[@]} -gt 0 ] || ROBOTS=(cafeteria/pepper-1 reception/pepper-1 common-room/pepper-1 lab/replay-1)
command -v openssl >/dev/null || { echo "make-certs.sh needs openssl (apt-get install openssl)" >&2; exit 1; }

umask 077
mkdir -p "$OUT/credentials"
cd "$OUT"
DAYS=30

key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1.key" 2>/dev/null; }

# The CA.
key ca
openssl req -x509 -new -key ca.key -sha256 -days "$DAYS" -subj "/CN=hri-fleet test CA" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" \
  -out ca.pem 2>/dev/null

# A certificate signed by the CA: name, extended key usages, optional SAN.
cert() {
  local name="$1" eku="$2" san="${3:-}"
  key "$name"
  openssl req -new -key "$name.key" -subj "/CN=$name" -out "$name.csr" 2>/dev/null
  {
    echo "basicConstraints=critical,CA:FALSE"
    echo "keyUsage=critical,digitalSignature"
    echo "extendedKeyUsage=$eku"
    [ -n "$san" ] && echo "subjectAltName=$san"
  } > "$name.ext"
  openssl x509 -req -in "$name.csr" -CA ca.pem -CAkey ca.key -CAcreateserial -days "$DAYS" -sha256 \
    -extfile "$name.ext" -out "$name.pem" 2>/dev/null
  rm -f "$name.csr" "$name.ext"
}

# Routers serve TLS and, as site routers, connect out with mutual TLS.
cert router serverAuth,clientAuth "IP:127.0.0.1,DNS:localhost"
cert site-router serverAuth,clientAuth "IP:127.0.0.1,DNS:localhost"
for role in actor replay learner monitor; do
  cert "$role" clientAuth
done
rm -f ca.srl

# One password per user; the dictionary for the router, a file per user.
: > users.txt
password() { openssl rand -hex 24; }
users=(replay learner monitor)
sites=()
for r in "${ROBOTS[@]}"; do
  site="${r%%/*}"
  robot="${r#*/}"
  [[ "$r" == */* && "$site$robot" =~ ^[A-Za-z0-9_-]+$ ]] || { echo "bad robot $r: use SITE/ROBOT" >&2; exit 2; }
  # The robot's actor, and its driver (docs/robot-protocol.md).
  users+=("actor-$site-$robot" "robot-$site-$robot")
  [[ " ${sites[*]} " == *" $site "* ]] || sites+=("$site")
done
# A site's router logs in to the central router as site-router-SITE.
for site in "${sites[@]}"; do
  users+=("site-router-$site")
done
for u in "${users[@]}"; do
  line="$u:$(password)"
  echo "$line" >> users.txt
  echo "$line" > "credentials/$u"
done
chmod 600 ./*.key users.txt credentials/*
chmod 644 ./*.pem
echo "secrets for ${#users[@]} users in $OUT"
