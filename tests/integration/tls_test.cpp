// smokevisd with TLS and a bearer token (what an operator configures to bind beyond loopback): the
// real client connects with --tls-ca and the token; a plaintext client, a client that does not trust
// the certificate, and a client without the token are all refused. The certificate is made here with
// the openssl command line (self-signed, SAN IP:127.0.0.1), valid one day.
#include <cstdlib>

#include "tests/integration/daemon_harness.h"

using namespace smokevis::test;

TEST(DaemonTls, TlsAndTokenTogetherAndEveryOtherCombinationRefused) {
  TempDir t("tls");
  const fs::path key = t.path / "key.pem", cert = t.path / "cert.pem", other_key = t.path / "k2.pem",
                 other_cert = t.path / "c2.pem";
  auto makeCert = [&](const fs::path& k, const fs::path& c) {
    const std::string cmd = "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=smokevisd-test -addext "
                            "subjectAltName=IP:127.0.0.1,DNS:localhost -keyout '" + k.string() + "' -out '" +
                            c.string() + "' > '" + (t.path / "openssl.log").string() + "' 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << readFileText(t.path / "openssl.log");
  };
  makeCert(key, cert);
  makeCert(other_key, other_cert);
  std::ofstream(t.path / "token") << "tls-token-42\n";

  Daemon d(t.path / "data", {"--tls-cert", cert.string(), "--tls-key", key.string(), "--token-file",
                             (t.path / "token").string()});
  d.start();
  const std::map<std::string, std::string> no_env_token{{"SMOKEVIS_TOKEN", ""}};
  const std::vector<std::string> tls{"--server", d.address(), "--tls-ca", cert.string(), "--timeout", "20"};

  // TLS + token: served.
  auto args = tls;
  for (const char* a : {"--token-file", "", "scene", "list"}) args.push_back(a);
  args[args.size() - 3] = (t.path / "token").string();
  ProcResult r = runClient(args, no_env_token);
  EXPECT_EQ(r.rc, 0) << r.err << d.log();

  // TLS without the token: UNAUTHENTICATED.
  args = tls;
  args.push_back("job");
  args.push_back("list");
  r = runClient(args, no_env_token);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("UNAUTHENTICATED"), std::string::npos) << r.err;

  // A certificate the client does not trust: the handshake fails, nothing is served (exit code 1:
  // the daemon is unreachable, not the user's input, which exits 2).
  args = {"--server", d.address(), "--tls-ca", other_cert.string(), "--timeout", "5", "scene", "list"};
  r = runClient(args, {{"SMOKEVIS_TOKEN", "tls-token-42"}});
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.err.find("UNAVAILABLE"), std::string::npos) << r.err;

  // Plaintext to a TLS port: refused.
  r = runClient({"--server", d.address(), "--timeout", "5", "scene", "list"}, {{"SMOKEVIS_TOKEN", "tls-token-42"}});
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.err.find("UNAVAILABLE"), std::string::npos) << r.err;

  // The token by environment works as well as by file.
  args = tls;
  args.push_back("scene");
  args.push_back("list");
  r = runClient(args, {{"SMOKEVIS_TOKEN", "tls-token-42"}});
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(d.alive());
  EXPECT_EQ(d.terminate(), 0);
}

// What an operator gets wrong: a key without its certificate, or an unreadable certificate.
TEST(DaemonTls, IncompleteTlsConfigurationIsAClearError) {
  TempDir t("tlsbad");
  ProcResult r = runProgram("smokevisd", {"--listen", "127.0.0.1:0", "--data-dir", (t.path / "d").string(),
                                          "--tls-key", (t.path / "missing.pem").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--tls-cert and --tls-key go together"), std::string::npos) << r.err;
  r = runProgram("smokevisd", {"--listen", "127.0.0.1:0", "--data-dir", (t.path / "d").string(), "--tls-cert",
                               (t.path / "missing.pem").string(), "--tls-key", (t.path / "missing.pem").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("missing.pem"), std::string::npos) << r.err;
}
