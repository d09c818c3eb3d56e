// The daemon keeps a scene's cache between jobs (issue 5, "Incremental"): a second ARIC study of the
// same held scene from the same camera reuses the records the first created, creates (almost) none
// and casts far fewer fill rays. Counted in rays, not seconds: tests never depend on the clock.
#include <nlohmann/json.hpp>

#include "tests/integration/daemon_harness.h"

using namespace smokevis::test;

TEST(DaemonIncremental, SecondStudyOnTheHeldSceneReusesTheFirstStudysRecords) {
  TempDir t("incremental");
  Daemon d(t.path / "data");
  d.start();
  const fs::path study = writeStudy(t.path / "s", 1, 24, 1, R"(, "method": "aric", "outputs": {"png": false})");
  auto run = [&](const std::string& out) {
    const ProcResult r =
        runClient({"--server", d.address(), "study", "submit", study.string(), "--wait", "--out", (t.path / out).string()});
    EXPECT_EQ(r.rc, 0) << r.err << d.log();
    return nlohmann::json::parse(readFileText(t.path / out / "study_stats.json"));
  };
  const auto first = run("first");
  const auto second = run("second");
  const auto& m1 = first["frames"][0]["method_stats"];
  const auto& m2 = second["frames"][0]["method_stats"];
  const int created1 = m1["records_created"], created2 = m2["records_created"];
  ASSERT_GT(created1, 10) << m1.dump();
  EXPECT_EQ(m1["records_reused"].get<int>(), 0);
  EXPECT_EQ(m2["records_reused"].get<int>(), m1["records"].get<int>()) << m2.dump();
  EXPECT_LE(created2 * 20, created1) << "the second study recreated what the held cache already had";
  EXPECT_LT(m2["fill_rays"].get<double>() * 5, m1["fill_rays"].get<double>()) << m1.dump() << "\n" << m2.dump();
  EXPECT_EQ(second["records_reused"].get<int>(), m1["records"].get<int>());

  // The daemon's cache statistics count the held records.
  const ProcResult r = runClient({"--server", d.address(), "cache", "stats"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find(std::to_string(m2["records"].get<int>()) + " records"), std::string::npos) << r.out;
  EXPECT_EQ(d.terminate(), 0);
}
