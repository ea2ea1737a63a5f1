#!/usr/bin/env bash
# deploy/security/make_security.sh DIR NAME:PUBTOPICS:SUBTOPICS ...
#
# The DDS Security files of a UVMS graph (DESIGN.md section 10.5), with openssl only; called by
# `uvms-compose security init`, which derives the identities and their topics from a scenario.
# Works unchanged with Fast DDS 2.9 and Cyclone DDS 0.10 (builtin plugins PKI-DH,
# Access-Permissions, AES-GCM-GMAC):
#   - one EC (prime256v1) CA, the identity CA and the permissions CA; an existing DIR/ca.key
#     is reused, so identities can be added later;
#   - per NAME an identity (NAME.key, NAME.pem, subject CN=NAME) and signed permissions
#     (NAME.permissions.p7s): publish PUBTOPICS, subscribe SUBTOPICS (comma-separated), deny
#     the rest;
#   - a signed governance file (governance.p7s) for every domain 0..230 (Cyclone refuses a larger max): unauthenticated
#     participants refused, join access control on, discovery, liveliness and data encrypted,
#     read and write access control on every topic.
# The permissions' subject_name is openssl's RFC 2253 form of the subject, the only form both
# vendors compare equal; file URIs are file:///abs (Fast DDS 2.9 refuses file:/abs).
set -euo pipefail

if [ $# -lt 2 ]; then
  sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
command -v openssl >/dev/null || { echo "make_security.sh: openssl not found (apt-get install openssl)" >&2; exit 1; }

DIR=$1; shift
SUBJ_EXTRA=${SUBJ_EXTRA:-}
NOT_BEFORE=${NOT_BEFORE:-2020-01-01T00:00:00}
NOT_AFTER=${NOT_AFTER:-2040-01-01T00:00:00}
CERT_START=${CERT_START:-20200101000000Z}
CERT_END=${CERT_END:-20400101000000Z}
CA_CN=${CA_CN:-UVMS DDS Security CA}

mkdir -p "$DIR"
cd "$DIR"
umask 077

xml_escape() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g'; }

# ---------------------------------------------------------------- CA
# "openssl ca" is used instead of "openssl x509 -req" because in OpenSSL 3.0 it is
# the only way to give explicit notBefore/notAfter dates.
mkdir -p .ca/newcerts
[ -f .ca/index.txt ] || : > .ca/index.txt
[ -f .ca/serial ]    || echo 1000 > .ca/serial
cat > .ca/ca.cnf <<'CNF'
[ ca ]
default_ca = dds_ca
[ dds_ca ]
dir            = .ca
database       = $dir/index.txt
new_certs_dir  = $dir/newcerts
serial         = $dir/serial
default_md     = sha256
policy         = policy_any
unique_subject = no
email_in_dn    = no
preserve       = yes
[ policy_any ]
commonName             = supplied
organizationName       = optional
organizationalUnitName = optional
countryName            = optional
stateOrProvinceName    = optional
localityName           = optional
[ req ]
distinguished_name = dn
[ dn ]
[ v3_ca ]
basicConstraints       = critical, CA:TRUE
keyUsage               = critical, keyCertSign, cRLSign, digitalSignature
subjectKeyIdentifier   = hash
authorityKeyIdentifier = keyid:always
[ v3_id ]
basicConstraints       = critical, CA:FALSE
keyUsage               = critical, digitalSignature, keyAgreement
subjectKeyIdentifier   = hash
authorityKeyIdentifier = keyid, issuer
CNF

ca_sign() { # $1 csr, $2 out, $3 extension section, [$4 non-empty => self-sign]
  local signer=(-cert ca.pem)
  [ -n "${4:-}" ] && signer=(-selfsign)
  openssl ca -batch -notext -config .ca/ca.cnf -extensions "$3" \
      -startdate "$CERT_START" -enddate "$CERT_END" \
      -keyfile ca.key "${signer[@]}" -in "$1" -out "$2" 2>.ca/last_error \
    || { echo "openssl ca failed for $2:" >&2; cat .ca/last_error >&2; exit 1; }
}

if [ ! -f ca.key ]; then
  openssl ecparam -name prime256v1 -genkey -noout -out ca.key
  openssl req -new -sha256 -key ca.key -config .ca/ca.cnf -subj "/CN=${CA_CN}" -out .ca/ca.csr
  ca_sign .ca/ca.csr ca.pem v3_ca selfsign
  echo "make_security.sh: created CA: $(openssl x509 -in ca.pem -noout -subject -startdate -enddate | tr '\n' ' ')"
else
  echo "make_security.sh: reusing the CA in $DIR"
fi

# ---------------------------------------------------------------- governance
cat > governance.xml <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>0</min><max>230</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
openssl smime -sign -text -in governance.xml -out governance.p7s -signer ca.pem -inkey ca.key

# ---------------------------------------------------------------- roles
topics_xml() { # $1 = comma list, $2 = indent
  local IFS=','; local t
  for t in $1; do
    [ -n "$t" ] && printf '%s<topic>%s</topic>\n' "$2" "$(printf '%s' "$t" | xml_escape)"
  done
  return 0
}

for spec in "$@"; do
  [[ "$spec" == *:* ]] || spec="$spec::"
  IFS=':' read -r role pubs subs <<<"$spec" || true
  pubs=${pubs:-}; subs=${subs:-}
  [[ "$role" =~ ^[A-Za-z0-9._-]+$ ]] || { echo "bad role name '$role'" >&2; exit 1; }

  openssl ecparam -name prime256v1 -genkey -noout -out "$role.key"
  openssl req -new -sha256 -key "$role.key" -config .ca/ca.cnf \
      -subj "/CN=${role}${SUBJ_EXTRA}" -out ".ca/$role.csr"
  ca_sign ".ca/$role.csr" "$role.pem" v3_id
  openssl verify -CAfile ca.pem "$role.pem" >/dev/null

  # subject_name = the certificate's subject in RFC 2253 syntax ("CN=writer", or
  # "C=DE,O=UVMS,CN=writer" for multi-RDN subjects).  NOT the OpenSSL oneline
  # form "/CN=writer" (rejected by Fast DDS 2.9, see README).
  dn=$(openssl x509 -in "$role.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')

  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="${role}_grant">
      <subject_name>$(printf '%s' "$dn" | xml_escape)</subject_name>
      <validity>
        <not_before>${NOT_BEFORE}</not_before>
        <not_after>${NOT_AFTER}</not_after>
      </validity>
EOF
    if [ -n "$pubs$subs" ]; then
      echo "      <allow_rule>"
      echo "        <domains>"
      echo "          <id_range><min>0</min><max>230</max></id_range>"
      echo "        </domains>"
      if [ -n "$pubs" ]; then
        echo "        <publish>"
        echo "          <topics>"
        topics_xml "$pubs" "            "
        echo "          </topics>"
        echo "        </publish>"
      fi
      if [ -n "$subs" ]; then
        echo "        <subscribe>"
        echo "          <topics>"
        topics_xml "$subs" "            "
        echo "          </topics>"
        echo "        </subscribe>"
      fi
      echo "      </allow_rule>"
    else
      # a grant needs at least one rule: deny everything explicitly
      cat <<EOF
      <deny_rule>
        <domains>
          <id_range><min>0</min><max>230</max></id_range>
        </domains>
        <publish>
          <topics>
            <topic>*</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>*</topic>
          </topics>
        </subscribe>
      </deny_rule>
EOF
    fi
    cat <<EOF
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } > "$role.permissions.xml"

  openssl smime -sign -text -in "$role.permissions.xml" -out "$role.permissions.p7s" \
      -signer ca.pem -inkey ca.key
  echo "make_security.sh: $role ($dn): publishes '${pubs}', subscribes '${subs}'"
done

# sanity: every signed document must verify against the CA
for f in governance.p7s *.permissions.p7s; do
  openssl smime -verify -in "$f" -CAfile ca.pem -out /dev/null 2>/dev/null \
    || { echo "S/MIME verification FAILED for $f" >&2; exit 1; }
done
chmod 644 ./*.pem ./*.xml ./*.p7s
echo "make_security.sh: DDS Security files in $(pwd)"
