// What a plant file's dds.security and dds.security_dir make of a participant, without DDS: the
// choice between an open and a secured bus, and the files an identity takes.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "crane/config/plant_config.h"
#include "crane/dds/security.h"

namespace crane::dds {
namespace {

namespace fs = std::filesystem;

config::PlantConfig plant(const std::string& dds_yaml, const std::string& source) {
  auto c = config::parse_plant_config("dds:\n" + dds_yaml, source);
  EXPECT_TRUE(c.ok()) << (c.ok() ? "" : c.error().message);
  return c.ok() ? *c : config::PlantConfig{};
}

class SecuritySettings : public ::testing::Test {
 protected:
  void SetUp() override {
    unsetenv("CRANE_SECURITY_DIR");
    dir_ = fs::temp_directory_path() / ("crane-security-settings-" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "certs");
  }
  void TearDown() override {
    unsetenv("CRANE_SECURITY_DIR");
    fs::remove_all(dir_);
  }
  std::string source() const { return (dir_ / "plant.yaml").string(); }
  fs::path dir_;
};

TEST_F(SecuritySettings, LoopbackWithoutADirectoryStaysOpen) {
  auto r = resolve_security(plant("  domain_id: 3\n", source()), "dispatcher", false);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->has_value());
}

TEST_F(SecuritySettings, ANetworkProfileNeedsSecurityOrAnExplicitOff) {
  auto refused = resolve_security(plant("  domain_id: 3\n", source()), "dispatcher", true);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, "security_required");
  EXPECT_NE(refused.error().message.find("dds.security: off"), std::string::npos) << refused.error().message;

  auto off = resolve_security(plant("  security: off\n", source()), "dispatcher", true);
  ASSERT_TRUE(off.ok()) << off.error().message;
  EXPECT_FALSE(off->has_value());
}

TEST_F(SecuritySettings, TheDirectoryIsRelativeToThePlantFileAndEachRoleTakesItsOwnFiles) {
  auto r = resolve_security(plant("  security_dir: certs\n", source()), "planner", false);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->has_value());
  const SecurityFiles& f = **r;
  EXPECT_EQ(f.dir, (dir_ / "certs").string());
  EXPECT_EQ(f.ca_cert, (dir_ / "certs" / "ca.cert.pem").string());
  EXPECT_EQ(f.governance, (dir_ / "certs" / "governance.p7s").string());
  EXPECT_EQ(f.cert, (dir_ / "certs" / "planner.cert.pem").string());
  EXPECT_EQ(f.key, (dir_ / "certs" / "planner.key.pem").string());
  EXPECT_EQ(f.permissions, (dir_ / "certs" / "planner.permissions.p7s").string());

  // security: off wins over a named directory.
  auto off = resolve_security(plant("  security: off\n  security_dir: certs\n", source()), "planner", false);
  ASSERT_TRUE(off.ok());
  EXPECT_FALSE(off->has_value());
}

TEST_F(SecuritySettings, TheEnvironmentNamesTheDirectoryForADeployment) {
  setenv("CRANE_SECURITY_DIR", (dir_ / "certs").c_str(), 1);
  auto r = resolve_security(plant("  domain_id: 3\n", source()), "mes", true);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->has_value());
  EXPECT_EQ((*r)->cert, (dir_ / "certs" / "mes.cert.pem").string());
}

TEST_F(SecuritySettings, UnknownIdentitiesAndMissingDirectoriesAreNamed) {
  auto role = resolve_security(plant("  security_dir: certs\n", source()), "intruder", false);
  ASSERT_FALSE(role.ok());
  EXPECT_EQ(role.error().code, "bad_identity");
  EXPECT_NE(role.error().message.find("intruder"), std::string::npos);

  auto missing = resolve_security(plant("  security_dir: nowhere\n", source()), "mes", false);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, "security_file");
  EXPECT_NE(missing.error().message.find("dds.security_dir"), std::string::npos) << missing.error().message;
  EXPECT_NE(missing.error().message.find((dir_ / "nowhere").string()), std::string::npos) << missing.error().message;
}

TEST_F(SecuritySettings, CheckingNamesTheFirstMissingFile) {
  auto files = security_files_in((dir_ / "certs").string(), "controller");
  ASSERT_TRUE(files.ok());
  auto error = check_security_files(*files);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code, "security_file");
  EXPECT_NE(error->message.find("ca.cert.pem: no such file"), std::string::npos) << error->message;
}

TEST_F(SecuritySettings, ThePluginsAreSwitchedOnWithFileUris) {
  auto files = security_files_in((dir_ / "certs").string(), "simulator");
  ASSERT_TRUE(files.ok());
  eprosima::fastdds::dds::DomainParticipantQos qos;
  add_security_properties(qos, *files);
  auto value = [&](const std::string& name) {
    for (const auto& p : qos.properties().properties())
      if (p.name() == name) return p.value();
    return std::string("<absent>");
  };
  EXPECT_EQ(value("dds.sec.auth.plugin"), "builtin.PKI-DH");
  EXPECT_EQ(value("dds.sec.access.plugin"), "builtin.Access-Permissions");
  EXPECT_EQ(value("dds.sec.crypto.plugin"), "builtin.AES-GCM-GMAC");
  EXPECT_EQ(value("dds.sec.auth.builtin.PKI-DH.private_key"), "file://" + files->key);
  EXPECT_EQ(value("dds.sec.access.builtin.Access-Permissions.permissions"), "file://" + files->permissions);
}

}  // namespace
}  // namespace crane::dds
