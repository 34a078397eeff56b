// The parts of the security files' checks that need no certificate (common/secure): a grant's
// fields and times, read as Fast DDS reads them, with errors that name the file and the field.
// The certificates, signatures and revocations are checked over real files by
// tests/security/secure_refusals.sh.
#include "aero/secure/security_files.h"

#include <gtest/gtest.h>

namespace aero::secure {
namespace {

const char* kGrant = R"(<?xml version="1.0" encoding="UTF-8"?>
<dds><permissions><grant name="plant">
  <subject_name> CN=plant,OU=lab,O=AERO </subject_name>
  <validity><not_before>2025-01-01T00:00:00</not_before>
            <not_after>2035-01-01T00:00:00</not_after></validity>
  <allow_rule/><default>DENY</default>
</grant></permissions></dds>)";

TEST(SecurityFiles, AGrantsSubjectAndValidityAreRead) {
  const Grant g = parse_grant(kGrant, "p.xml");
  EXPECT_EQ(g.subject_name, "CN=plant,OU=lab,O=AERO");
  EXPECT_EQ(g.not_before, "2025-01-01T00:00:00");
  EXPECT_EQ(g.not_after, "2035-01-01T00:00:00");
}

TEST(SecurityFiles, AMissingFieldIsNamedWithItsFile) {
  try {
    parse_grant("<grant><subject_name>CN=x</subject_name></grant>", "dir/p.p7s");
    FAIL() << "no error";
  } catch (const SecurityError& e) {
    EXPECT_STREQ(e.what(), "dir/p.p7s: no grant.validity.not_before in the document");
  }
}

TEST(SecurityFiles, TimesAreUtc) {
  EXPECT_EQ(parse_xml_time("1970-01-01T00:00:00", "f", "x"), 0);
  EXPECT_EQ(parse_xml_time("2025-01-01T00:00:00", "f", "x"), 1735689600);
}

TEST(SecurityFiles, ABadTimeNamesItsField) {
  try {
    parse_xml_time("2025-01-01 00:00", "dir/p.p7s", "grant.validity.not_after");
    FAIL() << "no error";
  } catch (const SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find("dir/p.p7s: field grant.validity.not_after"),
              std::string::npos)
        << e.what();
  }
}

TEST(SecurityFiles, AMissingLabOrIdentityIsSaid) {
  EXPECT_THROW(files_for("/nonexistent-lab", "plant"), SecurityError);
  try {
    files_for("/tmp", "no-such-identity");
    FAIL() << "no error";
  } catch (const SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find("no identity 'no-such-identity'"), std::string::npos);
  }
}

TEST(SecurityFiles, PropertiesTurnOnTheBuiltinPlugins) {
  SecurityFiles f;
  f.identity_ca = "/lab/ca/identity_ca.pem";
  f.certificate = "/lab/identities/plant/cert.pem";
  const auto p = dds_properties(f);
  const auto value = [&](const std::string& name) {
    for (const auto& [n, v] : p)
      if (n == name) return v;
    return std::string("(absent)");
  };
  EXPECT_EQ(value("dds.sec.auth.plugin"), "builtin.PKI-DH");
  EXPECT_EQ(value("dds.sec.access.plugin"), "builtin.Access-Permissions");
  EXPECT_EQ(value("dds.sec.crypto.plugin"), "builtin.AES-GCM-GMAC");
  EXPECT_EQ(value("dds.sec.auth.builtin.PKI-DH.identity_ca"), "file:///lab/ca/identity_ca.pem");
  EXPECT_EQ(value("dds.sec.auth.builtin.PKI-DH.identity_crl"), "(absent)");  // no CRL given
}

}  // namespace
}  // namespace aero::secure
