#include "hapticloc/eval/findings.hpp"

#include <cmath>
#include <cstdio>
#include <algorithm>

namespace hapticloc {

namespace {
std::string f3(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}
double fig(const ModelAggregate* a, const std::string& k) {
  if (!a) return std::nan("");
  const auto it = a->figures.find(k);
  return it == a->figures.end() ? std::nan("") : it->second.mean;
}
bool finite(std::initializer_list<double> v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}
}  // namespace

std::vector<Finding> paper_findings(const ExperimentResult& r, SvdFindingThresholds th) {
  std::vector<Finding> out;
  const std::vector<std::string> features = features_of(r.runs);
  const std::string P = "proprio", T = "proprio+tactile", G = "proprio+tactile-gmm", O = "proprio+tactile-gmm-onoff";
  for (const auto& f : features) {
    const auto *p = r.find(f, P), *t = r.find(f, T), *g = r.find(f, G), *o = r.find(f, O);
    {
      Finding x{"1", f, "Tactile data helps (Fig. 9)", "window_mean_error: proprio+tactile < proprio", "", false, true};
      const double a = fig(t, "window_mean_error"), b = fig(p, "window_mean_error");
      x.computable = finite({a, b});
      x.holds = x.computable && a < b;
      x.numbers = "proprio+tactile " + f3(a) + " vs proprio " + f3(b) + " in";
      out.push_back(x);
    }
    {
      Finding x{"2", f, "The mixture beats the single Gaussian (Fig. 11a)",
                "window_mean_error: proprio+tactile-gmm <= proprio+tactile", "", false, true};
      const double a = fig(g, "window_mean_error"), b = fig(t, "window_mean_error");
      x.computable = finite({a, b});
      x.holds = x.computable && a <= b;
      x.numbers = "proprio+tactile-gmm " + f3(a) + " vs proprio+tactile " + f3(b) + " in";
      out.push_back(x);
    }
    {
      Finding x{"3", f, "On/off-feature does not localize before contact; variance drops at contact (Fig. 12b)",
                "onoff: pre_contact_mean_error > 0.7 x prior error over the same bins; window_mean_variance < 0.5 x "
                "pre_contact_mean_variance; plain mixture's pre_contact_mean_error < onoff's",
                "", false, true};
      const double e = fig(o, "pre_contact_mean_error"), pe = fig(o, "pre_contact_prior_error");
      const double wv = fig(o, "window_mean_variance"), pv = fig(o, "pre_contact_mean_variance");
      const double ge = fig(g, "pre_contact_mean_error");
      x.computable = finite({e, pe, wv, pv, ge});
      x.holds = x.computable && e > 0.7 * pe && wv < 0.5 * pv && ge < e;
      x.numbers = "onoff pre-contact error " + f3(e) + " vs prior " + f3(pe) + " (ratio " + f3(e / pe) +
                  "); onoff variance window " + f3(wv) + " vs pre-contact " + f3(pv) + " in^2 (ratio " + f3(wv / pv) +
                  "); gmm pre-contact error " + f3(ge);
      out.push_back(x);
    }
    {
      Finding x{"4", f, "Full model localizes to < 0.2 in", "onoff post_contact_mean_error < 0.2 in", "", false, true};
      const double e = fig(o, "post_contact_mean_error");
      x.computable = finite({e});
      x.holds = x.computable && e < 0.2;
      x.numbers = "post-contact error " + f3(e) + " in";
      out.push_back(x);
    }
    {
      Finding x{"5", f, "A few dominant singular values and a long tail (Section III-D)",
                "mean over seeds of the uncentred spectrum: sigma_4/sigma_last > " + f3(th.fourth_over_last_min) +
                    " and sigma_last/sigma_1 < " + f3(th.last_max),
                "", false, true};
      std::vector<double> s4, sl;
      for (const auto& run : r.runs)
        if (run.feature == f && run.svd_uncentred.normalized.size() >= 4) {
          s4.push_back(run.svd_uncentred.normalized(3));
          sl.push_back(run.svd_uncentred.normalized(run.svd_uncentred.normalized.size() - 1));
        }
      const double a = stat_of(s4).mean, b = stat_of(sl).mean;
      x.computable = finite({a, b});
      x.holds = x.computable && a > th.fourth_over_last_min * b && b < th.last_max;
      x.numbers = "sigma_4/sigma_1 " + f3(a) + ", sigma_last/sigma_1 " + f3(b) + " (sigma_4/sigma_last " + f3(a / b) + ")";
      out.push_back(x);
    }
    {
      Finding x{"6", f, "Four dominant tactile dimensions, in the paper's form of Gamma (Section III-D)",
                "every seed's standardized spectrum (centred, unit-norm channels): sigma_4/sigma_1 >= " +
                    f3(th.four_dominant.fourth_min) + " and sigma_5/sigma_1 <= " + f3(th.four_dominant.fifth_max),
                "", false, true};
      std::size_t n = 0, ok = 0;
      std::string per_seed;
      for (const auto& run : r.runs) {
        const auto& s = run.svd_standardized.normalized;
        if (run.feature != f || s.size() < 5) continue;
        ++n;
        ok += four_dominant(s, th.four_dominant) ? 1 : 0;
        per_seed += (per_seed.empty() ? "" : "; ") + std::string("seed ") + std::to_string(run.seed) + ": " +
                    f3(s(3)) + ", " + f3(s(4));
      }
      x.computable = n > 0;
      x.holds = x.computable && ok == n;
      x.numbers = std::to_string(ok) + " of " + std::to_string(n) + " seeds (sigma_4/sigma_1, sigma_5/sigma_1: " +
                  per_seed + ")";
      out.push_back(x);
    }
  }
  return out;
}

}  // namespace hapticloc
