#include "hapticloc/eval/parameter_fit.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <span>
#include <set>
#include <thread>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/log_math.hpp"
#include "hapticloc/eval/evaluation.hpp"
#include "hapticloc/models/channel_groups.hpp"
#include "hapticloc/models/lazy_mixture_model.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc {

namespace {

constexpr double kRowFloor = -1e4;  // a held-out row scored -inf counts as this (nats), so means stay finite

const ModelRecipe& recipe_of(const std::string& name) {
  for (const auto& r : model_recipes())
    if (r.name == name) return r;
  std::string list;
  for (const auto& n : model_names()) list += (list.empty() ? "" : ", ") + n;
  throw ConfigError("fit: unknown model '" + name + "'; valid models: " + list);
}


Corpus subset(const Corpus& c, const std::vector<std::size_t>& rows) {
  Corpus out;
  out.source = c.source;
  out.channels = c.channels;
  out.sidecar = c.sidecar;
  std::vector<LogRow> r;
  r.reserve(rows.size());
  for (std::size_t i : rows) r.push_back(c.row(i));
  out.append(r);
  return out;
}

// Parallel for over [0, n) with `threads` workers, each with its own state made by `init`.
template <class Init, class Body>
void parallel_for(std::size_t n, std::size_t threads, Init init, Body body) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex m;
  auto worker = [&] {
    try {
      auto state = init();
      for (std::size_t i; (i = next++) < n;) body(i, state);
    } catch (...) {
      std::lock_guard lock(m);
      if (!failure) failure = std::current_exception();
      next = n;
    }
  };
  threads = std::max<std::size_t>(1, std::min(threads, n));
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

struct Fold {
  std::shared_ptr<const HapticMap> map;  // the other folds
  std::vector<std::size_t> scored;       // held-out rows scored by log-likelihood (a stride subsample)
  Corpus held_out;                       // held-out swipes filtered for Q and the re-draw fraction
};

struct Search {
  const FitConfig& cfg;
  std::vector<Fold> folds;
  const Corpus& corpus;
  std::size_t threads;
  std::size_t done = 0, total = 0;
  std::string what;

  void tick() {
    ++done;
    if (cfg.progress) cfg.progress(what, done, std::max(done, total));
  }

  // Mean held-out log p_g(z_i | x_i) of each part g of the model (one per sensor group, in
  // model_groups() order) over every fold's scored rows (exact path: no lattice). The parts are
  // independent factors (Eq. 8), so each group's values can be chosen by its own score. Only the
  // parts in `needed` are scored (the others' entries stay 0): a sweep of one group's parameter
  // need not evaluate the other factors, which do not change (e.g. the mixtures during prop's k).
  std::vector<double> log_likelihoods(const std::string& model, ModelConfig mc, const std::vector<std::size_t>& needed) {
    mc.state_grid = 0.0;
    std::vector<double> sum;
    std::size_t n = 0;
    for (const auto& f : folds) {
      mc.k = std::min(mc.k, f.map->size());
      for (auto& [g, v] : mc.groups)
        if (v.k) v.k = std::min(*v.k, f.map->size());
      const auto m = make_model(model, f.map, mc);
      const auto parts = m->components();
      sum.resize(parts.size(), 0.0);
      std::vector<char> use(parts.size(), 0);
      for (std::size_t p : needed)
        if (p < parts.size()) use[p] = 1;
      std::vector<std::vector<double>> ll(f.scored.size(), std::vector<double>(parts.size(), 0.0));
      parallel_for(
          f.scored.size(), threads,
          [&] {
            std::vector<std::unique_ptr<ModelWorkspace>> ws;
            for (std::size_t p = 0; p < parts.size(); ++p) ws.push_back(use[p] ? parts[p]->make_workspace() : nullptr);
            return ws;
          },
          [&](std::size_t j, std::vector<std::unique_ptr<ModelWorkspace>>& ws) {
            const std::size_t i = f.scored[j];
            StateMatrix x(1, 2);
            x << corpus.state(static_cast<Eigen::Index>(i), 0), corpus.state(static_cast<Eigen::Index>(i), 1);
            Eigen::VectorXd out(1);
            for (std::size_t p = 0; p < parts.size(); ++p) {
              if (!use[p]) continue;
              parts[p]->log_likelihood(x, corpus.z.row(static_cast<Eigen::Index>(i)).transpose(), out, *ws[p]);
              ll[j][p] = std::isfinite(out[0]) ? std::max(out[0], kRowFloor) : kRowFloor;
            }
          });
      for (const auto& row : ll)
        for (std::size_t p = 0; p < row.size(); ++p) sum[p] += row[p];
      n += ll.size();
    }
    tick();
    for (double& v : sum) v = n ? v / static_cast<double>(n) : -std::numeric_limits<double>::infinity();
    return sum;
  }

  // Mean L2 error of the filter over every step of every fold's held-out swipes (lower is better).
  double filter_error(const std::vector<MeasurementModelPtr>& models, const FilterConfig& fc) {
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t fi = 0; fi < folds.size(); ++fi) {
      const auto& f = folds[fi];
      const auto ranges = swipe_ranges(f.held_out);
      std::vector<std::pair<double, std::size_t>> per(ranges.size());
      LocalizerOptions lo;
      lo.filter = fc;
      lo.filter.threads = 1;
      // One localizer per worker: it restarts from a seed of the swipe at every new swipe, so the
      // result does not depend on which worker runs a swipe, and its workspace is made once.
      parallel_for(
          ranges.size(), threads, [&] { return std::make_unique<Localizer>(models[fi], f.map->bounds(), lo); },
          [&](std::size_t s, std::unique_ptr<Localizer>& lp) {
            Localizer& loc = *lp;
            // Scored over the swipe's second half: the first steps measure mostly the prior's width,
            // the second the accuracy the filter holds once it can have converged (docs/models.md).
            double e = 0;
            const std::size_t half = ranges[s].first + (ranges[s].second - ranges[s].first) / 2;
            for (std::size_t i = ranges[s].first; i < ranges[s].second; ++i) {
              const LogRow row = f.held_out.row(i);
              const auto out = loc.process(row);
              if (i >= half) e += norm(out.estimate.mean - *row.state);
            }
            per[s] = {e, ranges[s].second - half};
          });
      for (const auto& [e, k] : per) sum += e, n += k;
    }
    tick();
    return n ? sum / static_cast<double>(n) : std::numeric_limits<double>::infinity();
  }
};

struct Candidate {
  double value;
  bool is_default;
};

std::vector<Candidate> candidates(double paper, std::vector<double> others) {
  std::vector<Candidate> out{{paper, true}};
  std::sort(others.begin(), others.end());
  for (double v : others)
    if (v > 0 && std::isfinite(v) && std::abs(v - paper) > 1e-12 * std::abs(paper)) out.push_back({v, false});
  std::sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) { return a.value < b.value; });
  return out;
}

// Median step length of the hand between rows of a swipe (the scale of Q's candidates).
double median_step(const Corpus& c) {
  std::vector<double> d;
  for (std::size_t i = 1; i < c.size(); ++i)
    if (c.scan[i] == c.scan[i - 1] && c.swipe[i] == c.swipe[i - 1]) {
      const double s = std::hypot(c.hand(static_cast<Eigen::Index>(i), 0) - c.hand(static_cast<Eigen::Index>(i - 1), 0),
                                  c.hand(static_cast<Eigen::Index>(i), 1) - c.hand(static_cast<Eigen::Index>(i - 1), 1));
      if (s > 0) d.push_back(s);
    }
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace

std::vector<std::vector<double>> mixture_group_log_likelihoods(const HapticMap& map,
                                                               const std::vector<std::vector<std::size_t>>& groups,
                                                               Point2 x, const Eigen::Ref<const Eigen::VectorXd>& z,
                                                               double sigma_x,
                                                               const std::vector<std::vector<double>>& sigma_ts,
                                                               double cutoff_sigmas, std::size_t fallback_k,
                                                               const std::vector<std::vector<double>>& weights) {
  if (sigma_ts.size() != groups.size()) throw ConfigError("mixture_group_log_likelihoods: one Sigma_t set per group");
  if (!weights.empty() && weights.size() != groups.size())
    throw ConfigError("mixture_group_log_likelihoods: one weight set per group");
  std::vector<std::uint32_t> idx;
  map.index().radius(x, cutoff_sigmas * std::sqrt(sigma_x), idx);
  if (idx.empty()) {
    std::vector<double> dist;
    map.index().knn(x, std::clamp<std::size_t>(fallback_k, 1, map.size()), idx, dist);
  }
  const std::size_t n = idx.size();
  std::vector<double> log_phi(n), terms(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double dx = map.states()(idx[j], 0) - x.x, dy = map.states()(idx[j], 1) - x.y;
    log_phi[j] = -(dx * dx + dy * dy) / (2.0 * sigma_x);  // Eq. 9's phi; its constant cancels with eta
  }
  const double log_eta = -log_sum_exp(std::span<const double>(log_phi));
  std::vector<std::vector<double>> out(groups.size());
  std::vector<double> d2(n);
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const auto& g = groups[gi];
    // Sigma_t = diag(st * w_c): the squared distance weighted by 1 / w_c, and the determinant's
    // -0.5 sum log w_c.
    std::vector<double> inv_w(g.size(), 1.0);
    double log_w = 0.0;
    if (!weights.empty()) {
      if (weights[gi].size() != g.size()) throw ConfigError("mixture_group_log_likelihoods: one weight per channel");
      for (std::size_t k = 0; k < g.size(); ++k) inv_w[k] = 1.0 / weights[gi][k], log_w += std::log(weights[gi][k]);
    }
    for (std::size_t j = 0; j < n; ++j) {
      double s = 0;
      for (std::size_t k = 0; k < g.size(); ++k) {
        const auto c = static_cast<Eigen::Index>(g[k]);
        const double e = z[c] - map.measurements()(idx[j], c);
        s += e * e * inv_w[k];
      }
      d2[j] = s;
    }
    const double d = static_cast<double>(g.size());
    for (const double st : sigma_ts[gi]) {
      for (std::size_t j = 0; j < n; ++j) terms[j] = log_phi[j] - d2[j] / (2.0 * st);
      out[gi].push_back(log_sum_exp(std::span<const double>(terms)) + log_eta -
                        0.5 * (d * std::log(2.0 * std::numbers::pi * st) + log_w));
    }
  }
  return out;
}

std::vector<double> mixture_log_likelihoods(const HapticMap& map, const std::vector<std::vector<std::size_t>>& groups,
                                            Point2 x, const Eigen::Ref<const Eigen::VectorXd>& z, double sigma_x,
                                            const std::vector<double>& sigma_ts, double cutoff_sigmas,
                                            std::size_t fallback_k) {
  const auto per = mixture_group_log_likelihoods(map, groups, x, z, sigma_x,
                                                 std::vector<std::vector<double>>(groups.size(), sigma_ts),
                                                 cutoff_sigmas, fallback_k);
  std::vector<double> out(sigma_ts.size(), 0.0);
  for (const auto& g : per)
    for (std::size_t t = 0; t < g.size(); ++t) out[t] += g[t];
  return out;
}

FitResult fit_parameters(const Corpus& corpus, const FitConfig& cfg) {
  if (!corpus.has_state()) throw InputError(corpus.source, 0, "x", "fitting needs the state columns 'x' and 'y'");
  if (cfg.models.empty()) throw ConfigError("fit: no model named");
  for (const auto& m : cfg.models) (void)recipe_of(m);
  if (cfg.folds < 2) throw ConfigError("fit: at least 2 folds are needed");

  // Folds by scan when there are enough scans, else by swipe; never by row.
  const auto ranges = swipe_ranges(corpus);
  std::set<long> scans(corpus.scan.begin(), corpus.scan.end());
  const bool by_scan = scans.size() >= 3;
  const std::size_t units = by_scan ? scans.size() : ranges.size();
  const std::size_t nf = std::min(cfg.folds, units);
  if (nf < 2) throw ConfigError("fit: " + corpus.source + " has " + std::to_string(ranges.size()) +
                                " swipe(s); held-out fitting needs at least 2 swipes (folds are never split within a swipe)");
  std::vector<std::size_t> fold_of_row(corpus.size());
  {
    std::map<long, std::size_t> scan_index;
    for (long s : scans) scan_index.emplace(s, scan_index.size());
    for (std::size_t r = 0; r < ranges.size(); ++r)
      for (std::size_t i = ranges[r].first; i < ranges[r].second; ++i)
        fold_of_row[i] = (by_scan ? scan_index[corpus.scan[i]] : r) % nf;
  }
  FitResult result;
  result.fitted.corpus = corpus.source;
  result.fitted.folds = std::to_string(nf) + " folds by " + (by_scan ? "scan" : "swipe");

  const std::size_t threads = cfg.threads ? cfg.threads : std::max(1u, std::thread::hardware_concurrency());
  Search search{cfg, {}, corpus, threads, 0, 0, {}};
  for (std::size_t f = 0; f < nf; ++f) {
    std::vector<std::size_t> train, held;
    for (std::size_t i = 0; i < corpus.size(); ++i) (fold_of_row[i] == f ? held : train).push_back(i);
    Fold fold;
    fold.map = HapticMap::build(subset(corpus, train), MapConfig{std::min<std::size_t>(30, train.size())});
    const std::size_t stride = std::max<std::size_t>(1, held.size() / std::max<std::size_t>(1, cfg.max_rows_per_fold));
    for (std::size_t j = 0; j < held.size(); j += stride) fold.scored.push_back(held[j]);
    // Whole held-out swipes, an even stride of them.
    std::vector<std::pair<std::size_t, std::size_t>> hs;
    for (const auto& r : ranges)
      if (fold_of_row[r.first] == f) hs.push_back(r);
    const std::size_t sstride = std::max<std::size_t>(1, hs.size() / std::max<std::size_t>(1, cfg.max_swipes_per_fold));
    std::vector<std::size_t> rows;
    for (std::size_t j = 0; j < hs.size() && (rows.empty() || rows.size() < cfg.max_steps_per_fold); j += sstride)
      for (std::size_t i = hs[j].first; i < hs[j].second; ++i) rows.push_back(i);
    fold.held_out = subset(corpus, rows);
    search.folds.push_back(std::move(fold));
  }

  const auto full = HapticMap::build(corpus, MapConfig{std::min<std::size_t>(30, corpus.size())});
  const double r_k = neighbourhood_radius(*full, 30);
  const double step = median_step(corpus);
  const ModelConfig paper_model = cfg.model;
  const FilterConfig paper_filter = cfg.filter;

  // Candidate sets: the paper's value plus a geometric grid on the data's own scale.
  std::vector<double> ks{3, 5, 8, 12, 20, 45, 70, 100}, floors{0.005, 0.01, 0.02, 0.1, 0.2, 0.5};
  std::vector<double> sx, q, inject{0.01, 0.03, 0.3};
  for (int j = -10; j <= 0; ++j) sx.push_back(r_k * r_k * std::pow(2.0, j));
  for (int j = -6; j <= 1; ++j) q.push_back(step * step * std::pow(2.0, j));
  std::size_t min_fold = corpus.size();
  for (const auto& f : search.folds) min_fold = std::min(min_fold, f.map->size());

  for (const auto& name : cfg.models) {
    const ModelRecipe& rec = recipe_of(name);
    // The model's sensor groups (Eq. 8's factors): each gets its own k, floor, Sigma_x and Sigma_t,
    // chosen by its own part's held-out log-likelihood (the factors are independent, so the sum
    // is maximised by maximising each; the cost is that of one model-wide search).
    const auto groups = model_groups(rec, full->channels(), cfg.model);
    const bool multi = groups.size() > 1;
    auto is_gauss = [](PartKind k) { return k == PartKind::kProprioGaussian || k == PartKind::kTactileGaussians; };
    // Sigma_t's scale per group: the mean corpus variance of the group's channels.
    std::vector<std::vector<Candidate>> stc(groups.size());
    for (std::size_t g = 0; g < groups.size(); ++g) {
      double var = 0;
      for (std::size_t c : groups[g].channels) var += std::pow(full->channel_std()[static_cast<Eigen::Index>(c)], 2);
      var = groups[g].channels.empty() ? 1.0 : var / static_cast<double>(groups[g].channels.size());
      if (!(var > 0) || !std::isfinite(var)) var = 1.0;
      std::vector<double> st;
      for (int j = -24; j <= 0; ++j) st.push_back(var * std::pow(10.0, 0.25 * j));
      stc[g] = candidates(paper_model.gmm_sigma_t, st);
    }

    ModelConfig mc = paper_model;
    mc.groups.clear();
    struct Sweep {
      std::string param;
      std::vector<std::size_t> groups;  // the groups whose part the parameter changes
    };
    std::vector<Sweep> sweeps;
    std::vector<Candidate> kc;
    for (const auto& c : candidates(static_cast<double>(paper_model.k), ks))
      if (c.value <= static_cast<double>(min_fold)) kc.push_back(c);
    Sweep sk{"k", {}}, sf{"floor_fraction", {}}, so{"", {}};
    std::vector<std::size_t> joint;  // Eq. 9 parts: Sigma_x x Sigma_t jointly
    for (std::size_t g = 0; g < groups.size(); ++g) {
      if (is_gauss(groups[g].kind)) sk.groups.push_back(g), sf.groups.push_back(g);
      if (groups[g].kind == PartKind::kOnOffMixture) sf.groups.push_back(g), so.groups.push_back(g);
      if (groups[g].kind == PartKind::kTactileMixtures) joint.push_back(g);
    }
    if (!sk.groups.empty()) sweeps.push_back(sk);
    if (!sf.groups.empty()) sweeps.push_back(sf);
    if (!so.groups.empty()) {
      // On/off hybrid: Sigma_t first (the paper's value is in normalized units and can be far off for
      // raw channels, which would make the Sigma_x curve meaningless); then Sigma_x, then Sigma_t again.
      sweeps.push_back({"gmm_sigma_t", so.groups});
      sweeps.push_back({"gmm_sigma_x", so.groups});
      sweeps.push_back({"gmm_sigma_t", so.groups});
    }
    auto cands_of = [&](const std::string& p, std::size_t g) {
      if (p == "k") return kc;
      if (p == "floor_fraction") return candidates(paper_model.floor_fraction, floors);
      if (p == "gmm_sigma_x") return candidates(paper_model.gmm_sigma_x, sx);
      return stc[g];
    };
    for (const auto& sw : sweeps) search.total += cands_of(sw.param, sw.groups.front()).size();
    if (!joint.empty()) search.total += candidates(paper_model.gmm_sigma_x, sx).size() + (cfg.fit_filter ? 2 : 0);
    if (cfg.fit_filter) search.total += q.size() + 1 + inject.size() + 1;

    auto set = [](ModelConfig::GroupValues& v, const std::string& p, double x) {
      if (p == "k") v.k = static_cast<std::size_t>(x);
      else if (p == "floor_fraction") v.floor_fraction = x;
      else if (p == "gmm_sigma_x") v.gmm_sigma_x = x;
      else if (p == "gmm_sigma_t") v.gmm_sigma_t = x;
    };
    auto paper_value = [&](const std::string& p) {
      return p == "k" ? static_cast<double>(paper_model.k)
             : p == "floor_fraction" ? paper_model.floor_fraction
             : p == "gmm_sigma_x" ? paper_model.gmm_sigma_x : paper_model.gmm_sigma_t;
    };
    std::map<std::pair<std::string, std::size_t>, FittedParameter> chosen;  // (param, group)
    for (const auto& sw : sweeps) {
      search.what = name + ": " + sw.param;
      // Candidate sets per group (Sigma_t's differs by group's scale); all have the same length.
      std::vector<std::vector<Candidate>> cs;
      for (std::size_t g : sw.groups) cs.push_back(cands_of(sw.param, g));
      const std::size_t nc = cs.front().size();
      std::vector<std::vector<double>> score(sw.groups.size(), std::vector<double>(nc));
      for (std::size_t c = 0; c < nc; ++c) {
        ModelConfig trial = mc;
        for (std::size_t gi = 0; gi < sw.groups.size(); ++gi) set(trial.groups[groups[sw.groups[gi]].name], sw.param, cs[gi][c].value);
        const auto ll = search.log_likelihoods(name, trial, sw.groups);
        for (std::size_t gi = 0; gi < sw.groups.size(); ++gi) score[gi][c] = ll.at(sw.groups[gi]);
      }
      for (std::size_t gi = 0; gi < sw.groups.size(); ++gi) {
        const std::size_t g = sw.groups[gi];
        double best = -std::numeric_limits<double>::infinity(), best_v = 0, def_score = std::nan("");
        for (std::size_t c = 0; c < nc; ++c) {
          const double v = score[gi][c];
          if (cs[gi][c].is_default) def_score = v;
          // Ties go to the default (first strictly better wins; the default is scored in order).
          if (v > best + 1e-12 || (cs[gi][c].is_default && v >= best - 1e-12)) best = v, best_v = cs[gi][c].value;
        }
        for (std::size_t c = 0; c < nc; ++c)
          result.curves.push_back({name, sw.param, "held-out log-likelihood", cs[gi][c].value, score[gi][c],
                                   cs[gi][c].is_default, cs[gi][c].value == best_v, multi ? groups[g].name : ""});
        set(mc.groups[groups[g].name], sw.param, best_v);
        chosen[{sw.param, g}] = {name, sw.param, best_v, paper_value(sw.param), "held-out log-likelihood", best, def_score,
                                 nc, multi ? groups[g].name : ""};
      }
    }
    if (!joint.empty()) {
      // Sigma_x and Sigma_t jointly per Eq. 9 part (they trade off: a wide kernel in state needs a
      // wide one in z): for each Sigma_x the pairs and distances are found once and every group's
      // every Sigma_t scored on them.
      const auto sxc = candidates(paper_model.gmm_sigma_x, sx);
      // Sigma_t's shape too (ModelConfig::gmm_sigma_t_per_channel): every group is scored twice in
      // the same pass over its pairs, with the shared Sigma_t (entries 0..G-1: the paper's) and with
      // one scaled by each channel's variance (G..2G-1).
      std::vector<std::vector<std::size_t>> chans;
      std::vector<std::vector<double>> sts, weights;
      for (int shape = 0; shape < 2; ++shape)
        for (std::size_t g : joint) {
          chans.push_back(groups[g].channels);
          sts.emplace_back();
          for (const auto& c : stc[g]) sts.back().push_back(c.value);
          weights.push_back(shape ? sigma_t_weights(*full, groups[g].channels) : std::vector<double>(groups[g].channels.size(), 1.0));
        }
      search.what = name + ": Sigma_x x Sigma_t";
      // score[shape * G + group][a][t]
      std::vector<std::vector<std::vector<double>>> score(
          chans.size(), std::vector<std::vector<double>>(sxc.size(), std::vector<double>(sts.front().size(), 0.0)));
      std::size_t rows = 0;
      for (std::size_t a = 0; a < sxc.size(); ++a) {
        for (const auto& f : search.folds) {
          std::vector<std::vector<std::vector<double>>> per(f.scored.size());
          parallel_for(
              f.scored.size(), threads, [] { return 0; },
              [&](std::size_t j, int&) {
                const auto i = static_cast<Eigen::Index>(f.scored[j]);
                per[j] = mixture_group_log_likelihoods(*f.map, chans, {corpus.state(i, 0), corpus.state(i, 1)},
                                                       corpus.z.row(i).transpose(), sxc[a].value, sts,
                                                       paper_model.gmm_cutoff_sigmas, std::min(mc.k, f.map->size()),
                                                       weights);
              });
          for (const auto& v : per)
            for (std::size_t gi = 0; gi < chans.size(); ++gi)
              for (std::size_t t = 0; t < v[gi].size(); ++t)
                score[gi][a][t] += std::isfinite(v[gi][t]) ? std::max(v[gi][t], kRowFloor) : kRowFloor;
          if (a == 0) rows += per.size();
        }
        search.tick();
      }
      const std::size_t G = joint.size();
      // Per group and shape: the best (Sigma_x, Sigma_t) by held-out log-likelihood (ties: defaults).
      struct Best {
        std::size_t a, t;
      };
      std::vector<std::array<Best, 2>> best(G);
      std::vector<Best> dflt(G);
      for (std::size_t gi = 0; gi < G; ++gi) {
        const auto& tc = stc[joint[gi]];
        for (auto* shape : {&score[gi], &score[G + gi]})
          for (auto& row : *shape)
            for (double& v : row) v /= static_cast<double>(std::max<std::size_t>(rows, 1));
        for (std::size_t a = 0; a < sxc.size(); ++a)
          for (std::size_t t = 0; t < tc.size(); ++t)
            if (sxc[a].is_default && tc[t].is_default) dflt[gi] = {a, t};
        for (std::size_t sh = 0; sh < 2; ++sh) {
          Best bb = dflt[gi];
          const auto& sc = score[sh * G + gi];
          for (std::size_t a = 0; a < sxc.size(); ++a)
            for (std::size_t t = 0; t < tc.size(); ++t)
              if (sc[a][t] > sc[bb.a][bb.t] + 1e-12) bb = {a, t};
          best[gi][sh] = bb;
        }
      }
      auto with_shape = [&](ModelConfig m, std::size_t sh) {
        for (std::size_t gi = 0; gi < G; ++gi) {
          auto& gv = m.groups[groups[joint[gi]].name];
          gv.gmm_sigma_x = sxc[best[gi][sh].a].value;
          gv.gmm_sigma_t = stc[joint[gi]][best[gi][sh].t].value;
          gv.gmm_sigma_t_per_channel = sh == 1;
        }
        return m;
      };
      // Sigma_t's shape: by the filter's held-out error when the filter is fitted. The log-likelihood
      // at the true state scores the density's calibration there, not how it ranks the true state
      // against the others, which is what the shape changes and localization needs (measured on the
      // eFlesh recording: per channel -0.1 nats per row, yet 10 % lower filter error; docs/models.md).
      // Ties go to the paper's shared Sigma_t. Without the filter fit: per group by log-likelihood.
      std::vector<std::size_t> shape(G, 0);
      std::array<double, 2> ferr{std::nan(""), std::nan("")};
      const bool by_filter = cfg.fit_filter;
      if (by_filter) {
        search.what = name + ": Sigma_t shape";
        for (std::size_t sh = 0; sh < 2; ++sh) {
          std::vector<MeasurementModelPtr> models;
          for (const auto& f : search.folds) {
            ModelConfig m = with_shape(mc, sh);
            m.k = std::min(m.k, f.map->size());
            for (auto& [gn, v] : m.groups)
              if (v.k) v.k = std::min(*v.k, f.map->size());
            models.push_back(make_model(name, f.map, m));
          }
          ferr[sh] = search.filter_error(models, paper_filter);
        }
        if (ferr[1] < ferr[0] - 1e-12) std::fill(shape.begin(), shape.end(), 1);
      } else {
        for (std::size_t gi = 0; gi < G; ++gi) {
          const Best b0 = best[gi][0], b1 = best[gi][1];
          if (score[G + gi][b1.a][b1.t] > score[gi][b0.a][b0.t] + 1e-12) shape[gi] = 1;
        }
      }
      for (std::size_t gi = 0; gi < G; ++gi) {
        const std::size_t g = joint[gi], bs = shape[gi];
        const auto& tc = stc[g];
        const std::size_t ba = best[gi][bs].a, bt = best[gi][bs].t;
        const auto& sc = score[bs * G + gi];
        const double def = score[gi][dflt[gi].a][dflt[gi].t];
        const std::string gname = multi ? groups[g].name : "";
        // Curves: each parameter at the others' chosen values.
        for (std::size_t a = 0; a < sxc.size(); ++a)
          result.curves.push_back({name, "gmm_sigma_x", "held-out log-likelihood", sxc[a].value, sc[a][bt], sxc[a].is_default, a == ba, gname});
        for (std::size_t t = 0; t < tc.size(); ++t)
          result.curves.push_back({name, "gmm_sigma_t", "held-out log-likelihood", tc[t].value, sc[ba][t], tc[t].is_default, t == bt, gname});
        const std::string shape_crit = by_filter ? "held-out filter error, second half of swipes" : "held-out log-likelihood";
        auto shape_score = [&](std::size_t sh) {
          return by_filter ? ferr[sh] : score[sh * G + gi][best[gi][sh].a][best[gi][sh].t];
        };
        for (std::size_t sh = 0; sh < 2; ++sh)
          result.curves.push_back({name, "gmm_sigma_t_per_channel", shape_crit, static_cast<double>(sh), shape_score(sh),
                                   sh == 0, sh == bs, gname});
        const std::size_t n = sxc.size() * tc.size();
        chosen[{"gmm_sigma_x", g}] = {name, "gmm_sigma_x", sxc[ba].value, paper_model.gmm_sigma_x, "held-out log-likelihood",
                                      sc[ba][bt], def, n, gname};
        chosen[{"gmm_sigma_t", g}] = {name, "gmm_sigma_t", tc[bt].value, paper_model.gmm_sigma_t, "held-out log-likelihood",
                                      sc[ba][bt], def, n, gname};
        chosen[{"gmm_sigma_t_per_channel", g}] = {name, "gmm_sigma_t_per_channel", static_cast<double>(bs), 0.0,
                                                  shape_crit, shape_score(bs), shape_score(0), 2, gname};
      }
      mc = with_shape(mc, 0);
      for (std::size_t gi = 0; gi < G; ++gi) {
        auto& gv = mc.groups[groups[joint[gi]].name];
        gv.gmm_sigma_x = sxc[best[gi][shape[gi]].a].value;
        gv.gmm_sigma_t = stc[joint[gi]][best[gi][shape[gi]].t].value;
        gv.gmm_sigma_t_per_channel = shape[gi] == 1;
      }
    }
    // In the model's group order, each group's parameters in a fixed order.
    for (std::size_t g = 0; g < groups.size(); ++g)
      for (const std::string p : {"k", "floor_fraction", "gmm_sigma_x", "gmm_sigma_t", "gmm_sigma_t_per_channel"})
        if (auto it = chosen.find({p, g}); it != chosen.end()) result.fitted.values.push_back(it->second);
    // A one-group model stores model-wide values (as format version 2), so mc holds them model-wide too.
    if (!multi) {
      mc = mc.for_group(groups.front().name);
    }

    if (cfg.fit_filter) {
      // Q and the re-draw fraction: the filter's own error on held-out swipes, with the fitted model.
      std::vector<MeasurementModelPtr> models;
      for (const auto& f : search.folds) {
        ModelConfig m = mc;
        m.k = std::min(m.k, f.map->size());
        for (auto& [g, v] : m.groups)
          if (v.k) v.k = std::min(*v.k, f.map->size());
        models.push_back(make_model(name, f.map, m));
      }
      FilterConfig fc = paper_filter;
      for (const std::string param : {"process_var", "inject_fraction"}) {
        search.what = name + ": " + param;
        const bool is_q = param == "process_var";
        const auto cands = is_q ? candidates(paper_filter.process_var, q) : candidates(paper_filter.inject_fraction, inject);
        double best = std::numeric_limits<double>::infinity(), best_v = 0, def_score = std::nan("");
        std::vector<ValidationPoint> pts;
        for (const auto& c : cands) {
          FilterConfig trial = fc;
          (is_q ? trial.process_var : trial.inject_fraction) = c.value;
          const double score = search.filter_error(models, trial);
          pts.push_back({name, param, "held-out filter error, second half of swipes", c.value, score, c.is_default, false, ""});
          if (c.is_default) def_score = score;
          if (score < best - 1e-12 || (c.is_default && score <= best + 1e-12)) best = score, best_v = c.value;
        }
        for (auto& p : pts) p.chosen = p.value == best_v;
        result.curves.insert(result.curves.end(), pts.begin(), pts.end());
        (is_q ? fc.process_var : fc.inject_fraction) = best_v;
        result.fitted.values.push_back({name, param, best_v, is_q ? paper_filter.process_var : paper_filter.inject_fraction,
                                        "held-out filter error, second half of swipes", best, def_score, cands.size(), ""});
      }
    }
  }
  return result;
}

std::string validation_curves_csv(const FitResult& r) {
  std::string out = "model,parameter,criterion,value,score,default,chosen,group\n";
  char buf[128];
  for (const auto& p : r.curves) {
    std::snprintf(buf, sizeof buf, ",%.17g,%.10g,%d,%d,", p.value, p.score, p.is_default ? 1 : 0, p.chosen ? 1 : 0);
    out += p.model + "," + p.parameter + "," + p.criterion + buf + p.group + "\n";
  }
  return out;
}

std::vector<std::string> apply_fitted(const FittedParameters& fitted, const std::string& model, ModelConfig& mc,
                                      FilterConfig& fc, const std::vector<std::string>& overridden) {
  std::vector<std::string> applied;
  auto given = [&](const std::string& n) { return std::find(overridden.begin(), overridden.end(), n) != overridden.end(); };
  for (const auto& v : fitted.values) {
    if (v.model != model || given(v.name)) continue;
    if (!v.group.empty()) {  // one sensor group's value (format version 3)
      auto& g = mc.groups[v.group];
      if (v.name == "k") g.k = static_cast<std::size_t>(v.value);
      else if (v.name == "floor_fraction") g.floor_fraction = v.value;
      else if (v.name == "gmm_sigma_x") g.gmm_sigma_x = v.value;
      else if (v.name == "gmm_sigma_t") g.gmm_sigma_t = v.value;
      else if (v.name == "gmm_sigma_t_per_channel") g.gmm_sigma_t_per_channel = v.value != 0.0;
      else continue;  // a filter parameter is not per group: ignored
      if (std::find(applied.begin(), applied.end(), v.name) == applied.end()) applied.push_back(v.name);
      continue;
    }
    if (v.name == "k") mc.k = static_cast<std::size_t>(v.value);
    else if (v.name == "floor_fraction") mc.floor_fraction = v.value;
    else if (v.name == "gmm_sigma_x") mc.gmm_sigma_x = v.value;
    else if (v.name == "gmm_sigma_t") mc.gmm_sigma_t = v.value;
    else if (v.name == "gmm_sigma_t_per_channel") mc.gmm_sigma_t_per_channel = v.value != 0.0;
    else if (v.name == "process_var") fc.process_var = v.value;
    else if (v.name == "inject_fraction") fc.inject_fraction = v.value;
    else continue;  // a value this build does not know: ignored
    applied.push_back(v.name);
  }
  return applied;
}

}  // namespace hapticloc
