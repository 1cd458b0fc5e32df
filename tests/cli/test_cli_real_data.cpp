// Issue 10: the real sensor end to end, as docs/real-data.md runs it: the eFlesh recording in
// data/ -> examples/eflesh/import_eflesh.py -> hapticloc fit -> evaluate (no feature) on pass 5.
// Also the CLI's unit convention for lengths and areas.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/cli_support.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

using testing::read_text;
using testing::run_cli;
using testing::TempDir;

constexpr double kMm = 1.0 / 25.4;  // inches

class RealSensor : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const std::string d = dir_->path().string();
    const std::string src = HAPTICLOC_SOURCE_DIR;
    const std::string py = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string cmd = py + " '" + src + "/examples/eflesh/import_eflesh.py' --data '" + src +
                            "/data/eflesh-spatial-resolution' --out '" + d + "' > '" + d + "/import.txt' 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << read_text(d + "/import.txt");
    auto r = run_cli("train --corpus '" + d + "/train.csv' --out '" + d + "/plain.hlmap'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // ctest runs each test in its own process: the fit (seconds) is done only by the tests that need it.
  static nlohmann::json fit_and_evaluate() {
    const std::string d = dir_->path().string();
    // Fewer held-out rows and swipes than the defaults keep this test at seconds (docs/real-data.md
    // gives the numbers with the defaults).
    auto r = run_cli("fit --corpus '" + d + "/train.csv' --out '" + d + "/fit.hlmap' --rows-per-fold 100 --swipes-per-fold 4");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    r = run_cli("evaluate --map '" + d + "/fit.hlmap' --log '" + d + "/test.csv' --out '" + d +
                "/ev' --models tactile,tactile-gmm --converge-threshold 0.5mm --quiet");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(read_text(d + "/ev/summary.json"));
  }
  static void TearDownTestSuite() { delete dir_; }
  static TempDir* dir_;
};
TempDir* RealSensor::dir_ = nullptr;

// `hapticloc fit-results` with the recording (docs/results.md, "Findings with fitted parameters"):
// the section is written after what the document had, a rerun replaces it, the fitted mixture ends
// below the 1 mm pitch; a recording needs both corpora.
TEST_F(RealSensor, FitResultsWritesTheRecordingsSectionInPlace) {
  const std::string d = dir_->path().string(), doc = d + "/results.md";
  testing::write_text(doc, "# Results\n\nthe defaults' tables\n");
  const std::string cmd = "fit-results --features '' --seeds 1 --real-train '" + d + "/train.csv' --real-test '" + d +
                          "/test.csv' --real-label 'pass 5' --rows-per-fold 100 --swipes-per-fold 4 --out '" + doc + "'";
  for (int run = 0; run < 2; ++run) {
    const auto r = run_cli(cmd);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(r.err.empty()) << r.err;  // quiet when piped
  }
  const std::string text = read_text(doc);
  EXPECT_EQ(text.rfind("# Results\n\nthe defaults' tables\n\n<!-- hapticloc fit-results: begin -->", 0), 0u) << text;
  std::size_t sections = 0;
  for (auto p = text.find("<!-- hapticloc fit-results: begin -->"); p != std::string::npos;
       p = text.find("<!-- hapticloc fit-results: begin -->", p + 1))
    ++sections;
  EXPECT_EQ(sections, 1u);
  EXPECT_NE(text.find("### Real recording: pass 5"), std::string::npos);
  const std::string row = "| `tactile-gmm` | 1 | ";
  const auto at = text.find(row);
  ASSERT_NE(at, std::string::npos) << text;
  double defaults = 0, fitted = 0;
  ASSERT_EQ(std::sscanf(text.c_str() + at + row.size(), "%lf | %lf |", &defaults, &fitted), 2) << text.substr(at, 80);
  EXPECT_LT(fitted, 1.0);          // mm: below the grid pitch
  EXPECT_LT(fitted, defaults);     // the paper's Sigma_t is in other units (docs/real-data.md)
  const auto bad = run_cli("fit-results --features '' --real-train '" + d + "/train.csv' --out '" + d + "/x.md'");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--real-train and --real-test go together"), std::string::npos) << bad.err;
  // --out naming the recording's own test log is refused before anything is read or written.
  const std::string before = read_text(d + "/test.csv");
  const auto over = run_cli("fit-results --features '' --real-train '" + d + "/train.csv' --real-test '" + d +
                            "/test.csv' --out '" + d + "/test.csv'");
  EXPECT_EQ(over.exit_code, 2);
  EXPECT_NE(over.err.find("refusing to overwrite an input"), std::string::npos) << over.err;
  EXPECT_EQ(read_text(d + "/test.csv"), before);
}

TEST_F(RealSensor, ImporterSplitsPassesIntoTrainAndTest) {
  const std::string out = read_text(dir_->file("import.txt"));
  EXPECT_NE(out.find("5 passes, 155 sweeps; train.csv 3844 rows (passes 1-4), test.csv 961 rows; 15 channels"),
            std::string::npos)
      << out;
  EXPECT_EQ(read_text(dir_->file("test.csv.json")).find("\"unit\": \"mm\""), 1u);
}

// The real-data path on every run: fit on passes 1-4, evaluate pass 5 without a feature, and the
// evidence info and the curves show; an option overrides a fitted value.
TEST_F(RealSensor, FittedParametersLocalizeWithinOneMillimetre) {
  const nlohmann::json summary = fit_and_evaluate();
  const nlohmann::json* summary_ = &summary;
  ASSERT_EQ((*summary_)["test_swipes"], 31);
  for (const char* m : {"tactile", "tactile-gmm"}) {
    const auto& f = (*summary_)["models"][m];
    ASSERT_TRUE(f["final_mean_error"].is_number()) << m;
    EXPECT_LT(f["final_mean_error"].get<double>(), 1.0 * kMm) << m;  // the grid pitch
    EXPECT_LT(f["final_mean_error"].get<double>(), f["prior_mean_error"].get<double>()) << m;
  }

  // summary.json says which figures it holds.
  const auto& fig = (*summary_)["figures"];
  EXPECT_EQ(fig["final_mean_error_from"], "step_curve");
  EXPECT_TRUE(fig["absent"].contains("position_curve"));
  EXPECT_NE(fig["absent"]["window_mean_error"].get<std::string>().find("no feature"), std::string::npos);
  EXPECT_TRUE((*summary_)["models"]["tactile"]["window_mean_error"].is_null());
  EXPECT_TRUE((*summary_)["models"]["tactile"]["error_after_steps"].is_number());
  EXPECT_DOUBLE_EQ((*summary_)["converge_threshold"].get<double>(), 0.5 * kMm);
  EXPECT_TRUE(std::filesystem::exists(dir_->file("ev/step_curve.csv")));
  EXPECT_TRUE(std::filesystem::exists(dir_->file("ev/distance_curve.csv")));
  EXPECT_FALSE(std::filesystem::exists(dir_->file("ev/curve.csv")));

  // info shows the fitted values and their evidence; fit wrote the validation curves.
  auto r = run_cli("info '" + dir_->file("fit.hlmap") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("parameters: fitted on"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("4 folds by scan"), std::string::npos) << r.out;
  for (const char* p : {"gmm_sigma_x", "gmm_sigma_t", "process_var", "inject_fraction", " k ", "floor_fraction"})
    EXPECT_NE(r.out.find(p), std::string::npos) << p << "\n" << r.out;
  EXPECT_NE(r.out.find("mm2"), std::string::npos) << r.out;  // areas in the corpus's unit
  const std::string curves = read_text(dir_->file("fit.hlmap.curves.csv"));
  EXPECT_EQ(curves.rfind("model,parameter,criterion,value,score,default,chosen,group\n", 0), 0u);
  EXPECT_NE(curves.find("tactile-gmm,gmm_sigma_x,held-out log-likelihood"), std::string::npos);

  // A huge Q given on the command line must change the result the fitted map gives.
  const std::string d = dir_->path().string();
  r = run_cli("evaluate --map '" + d + "/fit.hlmap' --log '" + d + "/test.csv' --out '" + d +
              "/ev_q' --models tactile --process-var 100mm2 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto s = nlohmann::json::parse(read_text(d + "/ev_q/summary.json"));
  EXPECT_GT(s["models"]["tactile"]["final_mean_error"].get<double>(),
            (*summary_)["models"]["tactile"]["final_mean_error"].get<double>());
}

TEST_F(RealSensor, TrainedMapSaysItUsesThePapersDefaults) {
  const std::string d = dir_->path().string();
  const auto r = run_cli("info '" + d + "/plain.hlmap'");
  EXPECT_NE(r.out.find("parameters: the paper's defaults"), std::string::npos) << r.out;
}

// Lengths take a unit suffix; a bare number is inches; an area needs a squared unit.
TEST_F(RealSensor, LengthsAndAreasTakeAUnit) {
  const std::string d = dir_->path().string();
  const std::string base = "evaluate --map '" + d + "/plain.hlmap' --log '" + d + "/test.csv' --models tactile --quiet ";
  auto a = run_cli(base + "--out '" + d + "/u1' --converge-threshold 25.4mm --bin-width 2.54cm");
  auto b = run_cli(base + "--out '" + d + "/u2' --converge-threshold 1 --bin-width 1in");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  auto ja = nlohmann::json::parse(read_text(d + "/u1/summary.json")), jb = nlohmann::json::parse(read_text(d + "/u2/summary.json"));
  EXPECT_DOUBLE_EQ(ja["converge_threshold"].get<double>(), 1.0);
  EXPECT_EQ(ja["models"]["tactile"]["final_mean_error"], jb["models"]["tactile"]["final_mean_error"]);
  EXPECT_EQ(read_text(d + "/u1/distance_curve.csv"), read_text(d + "/u2/distance_curve.csv"));
  auto e = run_cli(base + "--out '" + d + "/u3' --process-var 0.5mm");
  EXPECT_EQ(e.exit_code, 2);
  EXPECT_NE(e.err.find("is an area: write the unit squared, e.g. 0.5mm2"), std::string::npos) << e.err;
  e = run_cli(base + "--out '" + d + "/u3' --converge-threshold 3ft");
  EXPECT_EQ(e.exit_code, 2);
  EXPECT_NE(e.err.find("unknown length unit 'ft'"), std::string::npos) << e.err;
  e = run_cli(base + "--out '" + d + "/u3' --sigma-x -1mm2");
  EXPECT_EQ(e.exit_code, 2);
  EXPECT_NE(e.err.find("out of range"), std::string::npos) << e.err;
}

}  // namespace
}  // namespace hapticloc
