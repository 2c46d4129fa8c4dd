// config/rig.yaml: the shipped file loads; bad values stop with one line
// naming the file, key and value.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <cstdlib>
#include <string>

#include "xvert/rig/rig_config.hpp"
#include "xvert/yaml/strict_yaml.hpp"

namespace xvert::rig {
namespace {

const std::string kRoot = XVERT_SOURCE_DIR;

TEST(RigConfig, ShippedFileLoads) {
  const RigParams r = LoadRig(kRoot + "/config/rig.yaml");
  EXPECT_EQ(r.name, "loopback");
  EXPECT_EQ(r.domain_id, 0);
  EXPECT_EQ(r.partition, "xvert_rig0");
  EXPECT_TRUE(std::filesystem::exists(r.qos_file)) << r.qos_file;
  EXPECT_DOUBLE_EQ(r.rate_hz, 200.0);
  EXPECT_EQ(r.priority, 80);
  EXPECT_TRUE(r.initial_peers.empty());
  EXPECT_EQ(r.fc_transport, "udp");
  EXPECT_EQ(r.fc_address, "127.0.0.1:47801");
  EXPECT_EQ(r.fc_bind, "127.0.0.1:47800");
  EXPECT_EQ(r.can_interface, "can0");
  EXPECT_FALSE(r.can_fd);
  EXPECT_EQ(r.can_base_id, 0x120);
  EXPECT_EQ(r.command_apply, "arrival");
  EXPECT_EQ(r.dds_priority, 0);
  // Secure by default, the files next to the build (scripts/security_setup.sh).
  EXPECT_TRUE(r.security_enabled);
  EXPECT_EQ(r.security_directory, (std::filesystem::path(kRoot) / "build/security").lexically_normal().string());
}

struct BadRig {
  const char* name;
  const char* from;
  const char* to;
  const char* key;
};

class BadRigTest : public ::testing::TestWithParam<BadRig> {};

TEST_P(BadRigTest, IsRejectedNamingTheKey) {
  const BadRig& c = GetParam();
  std::ifstream in(kRoot + "/config/rig.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find(c.from);
  ASSERT_NE(at, std::string::npos) << c.from;
  text.replace(at, std::string(c.from).size(), c.to);
  // Next to the shipped file so that the relative QoS path still resolves.
  const std::string path = kRoot + "/config/.rig_test_" + c.name + ".yaml";
  std::ofstream(path) << text;
  try {
    LoadRig(path);
    std::filesystem::remove(path);
    FAIL() << "accepted";
  } catch (const yaml::ConfigError& e) {
    std::filesystem::remove(path);
    EXPECT_EQ(e.key(), c.key) << e.what();
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos);
    EXPECT_NE(what.find(path), std::string::npos);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadRigTest,
    ::testing::Values(BadRig{"priority", "priority: 80", "priority: 120", "loop.priority"},
                      BadRig{"domain", "domain_id: 0", "domain_id: 300", "dds.domain_id"},
                      BadRig{"qos", "qos_file: dds/xvert_qos.xml", "qos_file: dds/none.xml", "dds.qos_file"},
                      BadRig{"rate", "rate_hz: 200", "rate_hz: fast", "loop.rate_hz"},
                      BadRig{"unknown", "lock_memory: true", "lock_memroy: true", "loop.lock_memroy"},
                      BadRig{"cpu", "cpu: 1 ", "cpu: -3 ", "loop.cpu"},
                      BadRig{"peers", "initial_peers: []", "initial_peers: 10.0.0.2", "dds.initial_peers"},
                      BadRig{"transport", "transport: udp", "transport: serial", "fc_link.transport"},
                      BadRig{"fc_port", "fc_address: 127.0.0.1:47801", "fc_address: 127.0.0.1:0", "fc_link.fc_address"},
                      BadRig{"bind", "bind: 127.0.0.1:47800", "bind: 127.0.0.1", "fc_link.bind"},
                      BadRig{"base_odd", "can_base_id: 0x120", "can_base_id: 0x121", "fc_link.can_base_id"},
                      BadRig{"base_wide", "can_base_id: 0x120", "can_base_id: 0x800", "fc_link.can_base_id"},
                      BadRig{"fd", "can_fd: false", "can_fd: no", "fc_link.can_fd"},
                      BadRig{"apply", "command_apply: arrival", "command_apply: late", "loop.command_apply"},
                      BadRig{"dds_priority", "dds_priority: 0", "dds_priority: 100", "loop.dds_priority"},
                      BadRig{"name_slash", "name: loopback", "name: lab/rig1", "name"},
                      BadRig{"name_space", "name: loopback", "name: \"rig 1\"", "name"},
                      BadRig{"sec_enabled", "enabled: true", "enabled: yes please", "security.enabled"},
                      BadRig{"sec_dir", "directory: ../build/security", "directory: \"\"", "security.directory"},
                      BadRig{"sec_unknown", "enabled: true", "enable: true", "security.enable"},
                      BadRig{"sec_missing", "directory: ../build/security", "", "security.directory"}),
    [](const ::testing::TestParamInfo<BadRig>& p) { return std::string(p.param.name); });

// The rig's DDS settings, each overridden by a process's flag when given;
// what the rig does not say (participant name, discovery tracking) is left.
TEST(RigConfig, DdsSettingsFromTheRigUnlessOverridden) {
  const RigParams r = LoadRig(kRoot + "/config/rig.yaml");
  dds::DdsConfig cfg;
  cfg.participant_name = "me";
  cfg.track_discovery = true;
  ApplyRigDds(r, {}, &cfg);
  EXPECT_EQ(cfg.domain_id, r.domain_id);
  EXPECT_EQ(cfg.partition, r.partition);
  EXPECT_EQ(cfg.qos_file, r.qos_file);
  EXPECT_EQ(cfg.shared_memory, r.shared_memory);
  EXPECT_EQ(cfg.initial_peers, r.initial_peers);
  EXPECT_EQ(cfg.rig_name, r.name);
  EXPECT_EQ(cfg.participant_name, "me");
  EXPECT_TRUE(cfg.track_discovery);

  DdsOverrides o;
  o.domain_id = 7;
  o.partition = "p";
  o.qos_file = "/q.xml";
  o.no_shm = true;
  o.initial_peers = {"10.0.0.2"};
  o.rig_name = "bench_2";
  ApplyRigDds(r, o, &cfg);
  EXPECT_EQ(cfg.rig_name, "bench_2");
  EXPECT_EQ(cfg.domain_id, 7);
  EXPECT_EQ(cfg.partition, "p");
  EXPECT_EQ(cfg.qos_file, "/q.xml");
  EXPECT_FALSE(cfg.shared_memory);
  EXPECT_EQ(cfg.initial_peers, std::vector<std::string>{"10.0.0.2"});
}

// Security: the rig's (on, its directory) with the process's role; the
// environment's directory over the rig's, --security-dir over both;
// --no-security turns it off, and so does the rig.
TEST(RigConfig, SecurityFromTheRigEnvironmentAndFlags) {
  ::unsetenv(kSecurityDirEnv);
  RigParams r = LoadRig(kRoot + "/config/rig.yaml");
  dds::DdsConfig cfg;
  DdsOverrides o;
  o.security_role = "server";
  ApplyRigDds(r, o, &cfg);
  EXPECT_TRUE(cfg.security.enabled);
  EXPECT_EQ(cfg.security.directory, r.security_directory);
  EXPECT_EQ(cfg.security.role, "server");

  ::setenv(kSecurityDirEnv, "/lab/ca", 1);
  ApplyRigDds(r, o, &cfg);
  EXPECT_EQ(cfg.security.directory, "/lab/ca");
  o.security_dir = "/flag/dir";
  ApplyRigDds(r, o, &cfg);
  EXPECT_EQ(cfg.security.directory, "/flag/dir");
  ::unsetenv(kSecurityDirEnv);

  o.no_security = true;
  ApplyRigDds(r, o, &cfg);
  EXPECT_FALSE(cfg.security.enabled);
  o.no_security = false;
  r.security_enabled = false;
  ApplyRigDds(r, o, &cfg);
  EXPECT_FALSE(cfg.security.enabled);
}

// The participant properties name the role's files; a missing file or an
// unknown role is one line, before Fast DDS is asked.
TEST(RigConfig, SecurityPropertiesNameTheRolesFiles) {
  const std::string dir = ::testing::TempDir() + "/xvert_sec_props";
  std::filesystem::create_directories(dir);
  for (const char* f : {"ca.pem", "monitor.pem", "monitor.key", "governance.p7s", "permissions_monitor.p7s"})
    std::ofstream(dir + "/" + f) << "x";
  dds::DdsConfig::Security s{true, dir, "monitor"};
  std::string err;
  const auto props = dds::SecurityProperties(s, &err);
  ASSERT_EQ(props.size(), 9u) << err;
  auto value = [&](const std::string& k) {
    for (const auto& [n, v] : props)
      if (n == k) return v;
    return std::string("(none)");
  };
  const std::string abs = std::filesystem::absolute(dir).string();
  EXPECT_EQ(value("dds.sec.auth.plugin"), "builtin.PKI-DH");
  EXPECT_EQ(value("dds.sec.access.plugin"), "builtin.Access-Permissions");
  EXPECT_EQ(value("dds.sec.crypto.plugin"), "builtin.AES-GCM-GMAC");
  EXPECT_EQ(value("dds.sec.auth.builtin.PKI-DH.identity_ca"), "file://" + abs + "/ca.pem");
  EXPECT_EQ(value("dds.sec.auth.builtin.PKI-DH.identity_certificate"), "file://" + abs + "/monitor.pem");
  EXPECT_EQ(value("dds.sec.auth.builtin.PKI-DH.private_key"), "file://" + abs + "/monitor.key");
  EXPECT_EQ(value("dds.sec.access.builtin.Access-Permissions.permissions_ca"), "file://" + abs + "/ca.pem");
  EXPECT_EQ(value("dds.sec.access.builtin.Access-Permissions.governance"), "file://" + abs + "/governance.p7s");
  EXPECT_EQ(value("dds.sec.access.builtin.Access-Permissions.permissions"),
            "file://" + abs + "/permissions_monitor.p7s");

  s.role = "server";  // no server.pem there
  err.clear();
  EXPECT_TRUE(dds::SecurityProperties(s, &err).empty());
  EXPECT_NE(err.find("server.pem not found"), std::string::npos) << err;
  s.role = "admin";
  err.clear();
  EXPECT_TRUE(dds::SecurityProperties(s, &err).empty());
  EXPECT_NE(err.find("unknown role 'admin'"), std::string::npos) << err;
  s.enabled = false;
  err.clear();
  EXPECT_TRUE(dds::SecurityProperties(s, &err).empty());
  EXPECT_TRUE(err.empty());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace xvert::rig
