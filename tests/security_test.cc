// DDS Security (docs/interfaces.md#security) through real processes on loopback: a keystore made by
// scripts/sweep-keys (openssl only), checked with openssl itself; a secured sweepd and
// sweep-bridge; sweepctl as the operator, the viewer, the daemon's own enclave, without security,
// with an identity from another CA, and with broken identities (expired, wrong subject, domain
// missing from the governance, tampered or foreign-signed permissions).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "daemon_harness.h"

namespace sweep::testing {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string Keys() { return std::string(SWEEP_SOURCE_DIR) + "/scripts/sweep-keys"; }

struct Outcome {
  int rc = -1;
  std::string out, err;
  double seconds = 0;
};

/// Runs a shell command line, stdout and stderr apart.
Outcome Sh(const std::string& cmd, const std::string& dir) {
  Outcome r;
  const auto t0 = std::chrono::steady_clock::now();
  r.rc = RunCommand(cmd + " 2>" + dir + "/last.err", &r.out);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.err = ReadAll(dir + "/last.err");
  return r;
}

std::string Sha(const std::string& path) {
  std::string out;
  RunCommand("sha256sum '" + path + "'", &out);
  return out.substr(0, 64);
}

class Secured : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    UseLoopback();
    lock_ = new DomainLock();
    ASSERT_GE(lock_->domain(), 0) << "no free test domain";
    dir_ = TempDir("security");
    const Outcome k = Sh(Keys() + " --out " + dir_ + "/keys --robot robot1 --robot robot2 --ros2 robot2 --days 30", dir_);
    ASSERT_EQ(k.rc, 0) << k.err;
    const Outcome rogue = Sh(Keys() + " --out " + dir_ + "/rogue --robot robot1", dir_);
    ASSERT_EQ(rogue.rc, 0) << rogue.err;
    sweepd_ = new Process();
    bridge_ = new Process();
    const std::string d = std::to_string(lock_->domain());
    sweepd_->Start(Bin("sweepd"), {"--domain", d, "--store", dir_ + "/store", "--keystore", dir_ + "/keys",
                                   "--enclave", "/sweep/robot1/sweepd"}, {}, dir_ + "/sweepd.log");
    bridge_->Start(Bin("sweep-bridge"), {"--domain", d, "--time-scale", "50", "--state-dir", dir_ + "/bridge-state",
                                         "--keystore", dir_ + "/keys", "--enclave", "/sweep/robot1/bridge"},
                   {}, dir_ + "/bridge.log");
    // Ready when the operator sees both in the fleet.
    const bool up = WaitFor([] {
      const Outcome r = Ctl("operator", "--json fleet");
      return r.rc == 0 && r.out.find("\"bridge\":\"idle\"") != std::string::npos;
    }, 30);
    ASSERT_TRUE(up) << ReadAll(dir_ + "/sweepd.log") << ReadAll(dir_ + "/bridge.log");
  }
  static void TearDownTestSuite() {
    if (bridge_) bridge_->Signal(SIGTERM);
    if (sweepd_) sweepd_->Signal(SIGTERM);
    delete bridge_;
    delete sweepd_;
    delete lock_;
    bridge_ = sweepd_ = nullptr;
    lock_ = nullptr;
  }

  /// sweepctl as `enclave` ("operator", "viewer", or a full name), from `keystore`.
  static Outcome Ctl(const std::string& enclave, const std::string& args, const std::string& keystore = "",
                 double timeout_s = 20) {
    const std::string e = enclave.empty() || enclave[0] == '/' ? enclave : "/sweep/" + enclave;
    std::string cmd = Bin("sweepctl") + " --domain " + std::to_string(lock_->domain()) + " --timeout " +
                      std::to_string(timeout_s);
    if (!e.empty()) cmd += " --keystore " + (keystore.empty() ? dir_ + "/keys" : keystore) + " --enclave " + e;
    return Sh(cmd + " " + args, dir_);
  }

  /// A copy of the keystore to break.
  static std::string CopyKeys(const std::string& name) {
    const std::string to = dir_ + "/" + name;
    fs::remove_all(to);
    fs::copy(dir_ + "/keys", to, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    return to;
  }

  /// Re-issues `enclave`'s certificate in keystore `ks` with `subject` and `days` (-1: expired
  /// yesterday), signed by the keystore's own identity CA.
  static void Reissue(const std::string& ks, const std::string& enclave, const std::string& subject, int days) {
    const std::string e = ks + "/enclaves" + enclave;
    const std::string cmd = "openssl req -new -key " + e + "/key.pem -subj '" + subject + "' -out " + dir_ +
                            "/x.csr && openssl x509 -req -in " + dir_ + "/x.csr -CA " + ks +
                            "/public/identity_ca.cert.pem -CAkey " + ks + "/private/identity_ca.key.pem -days " +
                            std::to_string(days) + " -sha256 -out " + e + "/cert.pem";
    const Outcome r = Sh(cmd, dir_);
    ASSERT_EQ(r.rc, 0) << r.err;
  }

  static std::string dir_;
  static DomainLock* lock_;
  static Process* sweepd_;
  static Process* bridge_;
};
std::string Secured::dir_;
DomainLock* Secured::lock_ = nullptr;
Process* Secured::sweepd_ = nullptr;
Process* Secured::bridge_ = nullptr;

TEST_F(Secured, TheKeystoreHasTheSros2LayoutAndOpensslVerifiesIt) {
  const std::string ks = dir_ + "/keys";
  for (const char* f : {"public/identity_ca.cert.pem", "public/permissions_ca.cert.pem", "private/identity_ca.key.pem",
                        "private/permissions_ca.key.pem", "enclaves/governance.p7s"})
    EXPECT_TRUE(fs::exists(ks + "/" + f)) << f;
  for (const char* e : {"/sweep/robot1/sweepd", "/sweep/robot1/bridge", "/sweep/robot2/robot", "/sweep/robot2/sweepd", "/sweep/robot2/bridge",
                        "/sweep/operator", "/sweep/viewer"}) {
    const std::string d = ks + "/enclaves" + e;
    for (const char* f : {"identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem", "governance.p7s",
                          "permissions.p7s"})
      EXPECT_TRUE(fs::exists(d + "/" + f)) << e << " " << f;
    struct stat st {};
    ASSERT_EQ(::stat((d + "/key.pem").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u) << e;
    // openssl agrees: the certificate is the identity CA's, the documents the permissions CA's,
    // and the grant's subject is exactly the certificate's.
    Outcome r = Sh("openssl verify -CAfile " + d + "/identity_ca.cert.pem " + d + "/cert.pem", dir_);
    EXPECT_EQ(r.rc, 0) << r.out << r.err;
    for (const char* doc : {"permissions.p7s", "governance.p7s"}) {
      r = Sh("openssl smime -verify -in " + d + "/" + doc + " -CAfile " + d + "/permissions_ca.cert.pem -out /dev/null", dir_);
      EXPECT_EQ(r.rc, 0) << e << " " << doc << ": " << r.err;
    }
    r = Sh("openssl x509 -in " + d + "/cert.pem -noout -subject -nameopt RFC2253", dir_);
    ASSERT_EQ(r.rc, 0);
    const std::string subject = r.out.substr(r.out.find('=') + 1, r.out.find('\n') - r.out.find('=') - 1);
    EXPECT_EQ(subject, std::string("CN=") + e);
    EXPECT_NE(ReadAll(d + "/permissions.p7s").find("<subject_name>" + subject + "</subject_name>"), std::string::npos);
  }
  // Only a robot given with --ros2 has a ROS 2 side, and only its bridge may use ROS topics,
  // those of its own namespace.
  EXPECT_FALSE(fs::exists(ks + "/enclaves/sweep/robot1/robot"));
  EXPECT_EQ(ReadAll(ks + "/enclaves/sweep/robot1/bridge/permissions.xml").find("cmd_vel"), std::string::npos);
  const std::string b2 = ReadAll(ks + "/enclaves/sweep/robot2/bridge/permissions.xml");
  EXPECT_NE(b2.find("<topic>rt/robot2/cmd_vel</topic>"), std::string::npos) << b2;
  EXPECT_EQ(b2.find("<topic>rt/*"), std::string::npos) << b2;
  struct stat st {};
  ASSERT_EQ(::stat((ks + "/private/identity_ca.key.pem").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  const std::string gov = ReadAll(ks + "/enclaves/governance.p7s");
  EXPECT_NE(gov.find("<allow_unauthenticated_participants>false"), std::string::npos);
  EXPECT_NE(gov.find("<enable_join_access_control>true"), std::string::npos);
  EXPECT_NE(gov.find("<discovery_protection_kind>ENCRYPT"), std::string::npos);
  EXPECT_NE(gov.find("<liveliness_protection_kind>ENCRYPT"), std::string::npos);
  EXPECT_NE(gov.find("<data_protection_kind>ENCRYPT"), std::string::npos);
}

TEST_F(Secured, SweepKeysIsIdempotentAddsRobotsAndRefusesToOverwriteSilently) {
  const std::string ks = CopyKeys("idem");
  const std::string key = ks + "/enclaves/sweep/operator/key.pem";
  const std::string before = Sha(key), ca = Sha(ks + "/private/identity_ca.key.pem");
  Outcome r = Sh(Keys() + " --out " + ks + " --robot robot1 --robot robot2 --ros2 robot2", dir_);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(Sha(key), before);
  EXPECT_EQ(Sha(ks + "/private/identity_ca.key.pem"), ca);
  r = Sh(Keys() + " --out " + ks + " --robot robot3", dir_);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(fs::exists(ks + "/enclaves/sweep/robot3/sweepd/cert.pem"));
  EXPECT_EQ(Sha(ks + "/private/identity_ca.key.pem"), ca);
  // An incomplete enclave is an error naming it, not a silent regeneration.
  fs::remove(ks + "/enclaves/sweep/viewer/cert.pem");
  r = Sh(Keys() + " --out " + ks + " --robot robot1", dir_);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("/sweep/viewer"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  r = Sh(Keys() + " --out " + ks + " --robot robot1 --force", dir_);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(Sha(ks + "/private/identity_ca.key.pem"), ca);
  EXPECT_TRUE(fs::exists(ks + "/enclaves/sweep/viewer/cert.pem"));
  // Bad arguments name the value.
  r = Sh(Keys() + " --out " + ks + " --robot 'a b'", dir_);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("'a b'"), std::string::npos) << r.err;
  r = Sh(Keys() + " --out " + ks + " --robot r --days 0", dir_);
  EXPECT_EQ(r.rc, 2);
  r = Sh(Keys() + " --out " + ks + " --robot robot1 --ros2 robot9", dir_);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("robot9"), std::string::npos) << r.err;
  // Another domain range than the keystore's governance is refused, not silently mixed.
  r = Sh(Keys() + " --out " + ks + " --robot robot1 --domains 0-9", dir_);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--domains"), std::string::npos) << r.err;
  // An enclave removed is made again with the same CAs (renewing one identity).
  const std::string ca_now = Sha(ks + "/private/identity_ca.key.pem");
  fs::remove_all(ks + "/enclaves/sweep/viewer");
  r = Sh(Keys() + " --out " + ks + " --robot robot1", dir_);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(fs::exists(ks + "/enclaves/sweep/viewer/permissions.p7s"));
  EXPECT_EQ(Sha(ks + "/private/identity_ca.key.pem"), ca_now);
  // A grant whose topics changed (here: robot1 now drives a ROS 2 robot) is signed anew with the
  // same key and certificate, and openssl verifies it.
  const std::string b1 = ks + "/enclaves/sweep/robot1/bridge";
  const std::string key1 = Sha(b1 + "/key.pem"), cert1 = Sha(b1 + "/cert.pem");
  r = Sh(Keys() + " --out " + ks + " --robot robot1 --ros2 robot1=arm1", dir_);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find("updated the grant of enclave /sweep/robot1/bridge"), std::string::npos) << r.err;
  EXPECT_NE(ReadAll(b1 + "/permissions.xml").find("<topic>rt/arm1/cmd_vel</topic>"), std::string::npos);
  EXPECT_EQ(Sha(b1 + "/key.pem"), key1);
  EXPECT_EQ(Sha(b1 + "/cert.pem"), cert1);
  r = Sh("openssl smime -verify -in " + b1 + "/permissions.p7s -CAfile " + ks + "/public/permissions_ca.cert.pem -out /dev/null", dir_);
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(fs::exists(ks + "/enclaves/sweep/robot1/robot/cert.pem"));
}

TEST_F(Secured, TheOperatorCanDoEverything) {
  const std::string inst = dir_ + "/wall.json";
  std::ofstream(inst) << WallPanelMission();
  Outcome r = Ctl("operator", "--json status");
  ASSERT_EQ(r.rc, 0) << r.err;
  r = Ctl("operator", "--json mission " + inst);
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string plan = json::parse(r.out)["plan"];
  r = Ctl("operator", "--json trajectory --plan " + plan);
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string traj = json::parse(r.out)["trajectory"];
  r = Ctl("operator", "--json execute --trajectory " + traj, "", 120);
  ASSERT_EQ(r.rc, 0) << r.err << ReadAll(dir_ + "/bridge.log");
  EXPECT_EQ(json::parse(r.out)["status"], "completed");
  // The e-stop works under security: acknowledged by the bridge, refuses the next execution.
  r = Ctl("operator", "--json estop");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(json::parse(r.out)["acknowledged"].get<bool>()) << r.out;
  r = Ctl("operator", "--json trajectory --plan " + plan);
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string traj2 = json::parse(r.out)["trajectory"];
  r = Ctl("operator", "execute --trajectory " + traj2);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("emergency stop"), std::string::npos) << r.err;
  r = Ctl("operator", "--json estop --release");
  ASSERT_EQ(r.rc, 0) << r.err;
  r = Ctl("operator", "--json plans");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find(plan), std::string::npos);
}

TEST_F(Secured, AParticipantWithoutSecuritySeesNothing) {
  Outcome r = Ctl("", "status", "", 2);
  EXPECT_EQ(r.rc, 5) << r.out << r.err;
  EXPECT_LT(r.seconds, 6 * SWEEP_TIME_SCALE);
  r = Ctl("", "--json fleet", "", 2);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.out.find("robot1"), std::string::npos) << r.out;
  // Nor can it stop the robot: its e-stop reaches no bridge (no acknowledgement, exit 5).
  r = Ctl("", "estop", "", 2);
  EXPECT_EQ(r.rc, 5) << r.out << r.err;
}

TEST_F(Secured, AnIdentityFromAnotherCaIsRefused) {
  const Outcome r = Ctl("operator", "status", dir_ + "/rogue", 2);
  EXPECT_EQ(r.rc, 5) << r.out << r.err;
  EXPECT_EQ(Ctl("operator", "status").rc, 0);  // and the daemon keeps serving
}

TEST_F(Secured, TheViewerReadsButCannotChangeAnything) {
  Outcome r = Ctl("viewer", "--json status");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["robot"], "robot1");
  ASSERT_EQ(Ctl("viewer", "--json plans").rc, 0);
  r = Ctl("viewer", "--json fleet");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("robot1"), std::string::npos) << r.out;
  const std::string inst = dir_ + "/wall_v.json";
  std::ofstream(inst) << WallPanelMission();
  const std::string scan = std::string(SWEEP_TEST_DATA) + "/pcl_clouds/table_scene_mug_stereo_textured.pcd";
  const std::vector<std::pair<std::string, std::string>> forbidden = {
      {"scan upload --cloud " + scan, "UploadRequest"},
      {"mission " + inst, "MissionRequest"},
      {"execute --trajectory traj-x", "ExecuteRequest"},
      {"trajectory --plan plan-x", "TrajectoryRequest"},
      {"estop", "rt/robot1/estop"},
      {"estop --release", "rt/robot1/estop"}};
  for (const auto& [args, topic] : forbidden) {
    r = Ctl("viewer", args);
    EXPECT_EQ(r.rc, 6) << args << ": " << r.err;
    EXPECT_NE(r.err.find("/sweep/viewer"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(topic), std::string::npos) << r.err;
    EXPECT_LT(r.seconds, 5 * SWEEP_TIME_SCALE) << args;  // at once, not after a timeout
  }
}

TEST_F(Secured, OnlyTheOperatorWritesTheEstop) {
  // The daemon's own identity may not touch the e-stop (its grant denies the topic).
  const Outcome r = Ctl("/sweep/robot1/sweepd", "estop");
  EXPECT_EQ(r.rc, 6) << r.err;
  EXPECT_NE(r.err.find("rt/robot1/estop"), std::string::npos) << r.err;
  // Nor may robot2's daemon act on robot1's services.
  const Outcome s = Ctl("/sweep/robot2/sweepd", "status");
  EXPECT_EQ(s.rc, 6) << s.err;
}

TEST_F(Secured, BrokenIdentitiesAreRefusedAtStartNamingTheFileAndTheReason) {
  struct Case {
    std::string name, why;
    std::function<std::string()> make;  // returns the keystore to use
  };
  const std::vector<Case> cases = {
      {"expired", "has expired", [] {
         const std::string ks = CopyKeys("expired");
         Reissue(ks, "/sweep/operator", "/CN=\\/sweep\\/operator", -1);
         return ks;
       }},
      {"subject", "does not match the subject", [] {
         const std::string ks = CopyKeys("subject");
         Reissue(ks, "/sweep/operator", "/CN=\\/sweep\\/somebody", 5);
         return ks;
       }},
      {"domain", "no rule for DDS domain", [] {
         const std::string ks = dir_ + "/narrow";
         fs::remove_all(ks);
         const Outcome r = Sh(Keys() + " --out " + ks + " --robot robot1 --domains 0-5", dir_);
         EXPECT_EQ(r.rc, 0) << r.err;
         return ks;
       }},
      {"tampered", "changed after it was signed", [] {
         const std::string ks = CopyKeys("tampered");
         const std::string p = ks + "/enclaves/sweep/operator/permissions.p7s";
         std::string text = ReadAll(p);
         const auto at = text.find("rq/*");
         EXPECT_NE(at, std::string::npos);
         text.replace(at, 4, "rq/x");
         std::ofstream(p) << text;
         return ks;
       }},
      {"foreign", "signed by a CA other than", [] {
         const std::string ks = CopyKeys("foreign");
         fs::copy_file(dir_ + "/rogue/enclaves/sweep/operator/permissions.p7s",
                       ks + "/enclaves/sweep/operator/permissions.p7s", fs::copy_options::overwrite_existing);
         return ks;
       }},
  };
  for (const auto& c : cases) {
    const std::string ks = c.make();
    const Outcome r = Ctl("operator", "status", ks, 3);
    EXPECT_EQ(r.rc, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.why), std::string::npos) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(ks + "/enclaves/"), std::string::npos) << c.name << ": " << r.err;
  }
  // A missing enclave and a keystore without --enclave are usage errors.
  Outcome r = Ctl("/sweep/nobody", "status");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("/sweep/nobody"), std::string::npos) << r.err;
  // sweepd itself exits 2 at start-up with a tampered keystore, and the running one keeps serving.
  Process bad;
  bad.Start(Bin("sweepd"), {"--domain", std::to_string(lock_->domain()), "--robot", "robot2", "--store",
                            dir_ + "/store-bad", "--keystore", dir_ + "/tampered", "--enclave", "/sweep/operator"},
            {}, dir_ + "/sweepd-bad.log");
  const int st = bad.Wait(20);
  ASSERT_TRUE(WIFEXITED(st)) << st;
  EXPECT_EQ(WEXITSTATUS(st), 2) << ReadAll(dir_ + "/sweepd-bad.log");
  EXPECT_NE(ReadAll(dir_ + "/sweepd-bad.log").find("permissions.p7s"), std::string::npos);
  EXPECT_EQ(Ctl("operator", "status").rc, 0);
}

}  // namespace
}  // namespace sweep::testing
