#pragma once
// Every parameter of the swipe simulator, with the paper's setup as defaults (docs/simulator.md
// lists each one and where each noise source of Section III-A is modelled). Lengths in inches,
// forces in newtons, times in seconds.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "hapticloc/core/types.hpp"

namespace hapticloc::sim {

/// Section III-A: how the patch is scanned.
struct ProtocolConfig {
  double patch_size = 2.25;          ///< square patch [0, patch_size]^2 of the material frame
  int train_scans = 6;               ///< training scans (paper: 6, ~25,000 pairs)
  int swipes_per_scan = 23;          ///< paper: 23
  double swipe_spacing = 0.1;        ///< lateral distance between swipes (paper: ~0.1)
  double scan_offset_jitter = 0.05;  ///< each training scan's lines shifted by U(-j, j) laterally
  int samples_per_swipe = 182;       ///< paper: ~182
  double sample_spacing = 0.011;     ///< nominal distance between samples (paper: ~0.011)
  double speed = 1.3;                ///< in/s (paper: ~1.3); sample period = spacing / speed
  double return_time = 1.0;          ///< s between the end of one swipe and the start of the next
  int test_swipes = 20;              ///< one test scan of 20 swipes (paper: 20)
  /// Test swipes are centred on the band of thumb lines from which a fingertip's centre line crosses
  /// the feature; 0 (auto) spreads them over that band: ~0.084 in for the bump, ~0.076 snap, ~0.068 grommet.
  double test_swipe_spacing = 0.0;
  Point2 base_offset{-14.6, 3.2};    ///< material-frame origin in the robot base frame (hand_x, hand_y)
};

/// The hand (Section II-B, III-C): thumb fixed, index and middle fingertips pressing through the material.
struct HandConfig {
  double squeeze_force = 0.75;        ///< N each finger pushes against the thumb (paper: ~0.75)
  double tip_radius = 0.15;           ///< fingertip contact-patch radius; height/slope averaged over it
  Point2 index_offset{0.04, -0.29};   ///< index contact point minus thumb tip, material plane
  Point2 middle_offset{0.02, 0.31};   ///< middle contact point minus thumb tip, material plane
  double index_gap = 0.15;            ///< rest distance of the index tip from the thumb, normal to the material
  double middle_gap = 0.22;           ///< the middle tip rests slightly further out (Section III-C)
  /// A finger pushed out by height h also moves laterally by gain * h (the proximal joint's arc):
  /// the index towards the middle finger, the middle finger away from the index.
  double index_lateral_gain = 0.45;
  double middle_lateral_gain = 0.12;
  double compliance = 0.1;            ///< material compression, inches per unit relative squeeze change
  double cap_radius = 0.3;            ///< contact-cap curvature radius across the finger (y): where on the cap contact lands
  double cap_radius_along = 1.0;      ///< the cap's (gentler) curvature radius along the finger, i.e. along the swipe (x)
  double damping = 0.12;              ///< N per in/s of fingertip rise speed (torque-loop lag)
  double gauge_offset = 0.6;          ///< norm of the fixed gauge offset relative to squeeze_force
  double gauge_nonlinearity = 0.15;   ///< weight of the second-order load terms
  std::uint64_t calibration_seed = 0x5232'4c4f'4144'4331ULL;  ///< fixed "robot": gauge matrices
};

/// The material around the feature: smooth, repeatable tactile variation over the featureless
/// region (Section IV: what lets the plain mixture localize early). Drawn from the run seed.
struct MaterialConfig {
  double friction = 0.35;             ///< mean Coulomb friction of fingertip on material
  double friction_variation = 0.08;   ///< relative rms of the smooth friction field
  double stiffness_variation = 0.05;  ///< relative rms of the smooth stiffness field
  int variation_waves = 6;            ///< plane waves per field
  double wavelength_min = 0.6;        ///< inches
  double wavelength_max = 2.0;        ///< inches
};

/// Noise sources of Section III-A, all drawn from the run seed.
struct NoiseConfig {
  double prop_sigma = 0.003;          ///< iid noise on each pairwise distance, inches
  double tactile_sigma = 0.05;        ///< iid gauge noise, fraction of the nominal gauge-signal rms
  double squeeze_sigma = 0.04;        ///< per swipe and finger relative squeeze error (torque controller)
  double stick_slip = 0.3;            ///< relative std of the distance between samples (stiction)
  double stick_slip_corr = 0.6;       ///< AR(1) correlation of the arm's lag behind its commanded ramp
  double wander_sigma = 0.012;        ///< rms lateral wander along a swipe, inches
  double wander_length = 0.3;         ///< correlation length of the wander, inches
  double lateral_offset_sigma = 0.008;  ///< per-swipe error of the commanded swipe line, inches
  double start_sigma = 0.01;          ///< per-swipe error of the start position along the swipe
  double material_shift_sigma = 0.03;   ///< per swipe and axis, training only: recorded state is off by this
  double test_material_shift_sigma = 0.0;  ///< same for the test scan (0: exact ground truth)
  /// Section III-A: shifts are "stochastic in some regions of state space": where a fingertip rides
  /// a feature's rim it drags the material by a per-swipe N(0, s^2) amount per axis (training only),
  /// fading in and out with the fingertip's distance to the rim. The paper's Sigma_x of Eq. 9
  /// (sqrt(0.0075) = 0.087 in) is of this order.
  double edge_drag_sigma = 0.1;
  double test_edge_drag_sigma = 0.0;  ///< same for the test scan (0: exact ground truth)
  double edge_slip = 0.08;            ///< lateral displacement of a fingertip that stays on / slides off
  double edge_stay_probability = 0.5; ///< per swipe and finger Bernoulli: stay on the edge
};

/// A different day (day B, issue 12; docs/simulator.md "Drift"): what changes between the training
/// day and a later test day, all scaled by `level` (D; 0 = the training day) and drawn from `seed`.
/// D = 1 is "a different day" without recalibration: per load-cell channel a zero offset of rms
/// `gauge_offset` times the rest gauge rms and a gain change of rms `gauge_gain`; a change of the
/// squeeze force of rms `squeeze` (tendon-tension offsets feed the torque controller); the feature
/// `feature_size` larger or smaller and `feature_stiffness` stiffer or softer (rms, relative).
struct DriftConfig {
  double level = 0.0;                ///< D >= 0
  std::uint64_t seed = 0;            ///< the day's draws
  double gauge_offset = 0.3;         ///< per-channel zero offset rms at D = 1, fraction of the rest gauge rms
  double gauge_gain = 0.05;          ///< per-channel relative gain change rms at D = 1
  double squeeze = 0.08;             ///< relative squeeze-force change rms at D = 1
  double feature_size = 0.03;        ///< relative feature size change rms at D = 1
  double feature_stiffness = 0.1;    ///< relative feature stiffness change rms at D = 1
};

struct SimConfig {
  std::string feature = "bump";       ///< feature_by_name()
  ProtocolConfig protocol;
  HandConfig hand;
  MaterialConfig material;
  NoiseConfig noise;
  DriftConfig drift;
};

/// Throws ConfigError naming the first invalid parameter (non-positive counts or sizes, negative
/// sigmas, probabilities outside [0, 1], unknown feature) or the first beyond a limit that bounds a
/// run's time and memory (real values within +-1e6, counts <= 100000, <= 1e7 simulated rows,
/// variation_waves <= 1000; docs/simulator.md).
void validate(const SimConfig& config);

nlohmann::json to_json(const SimConfig& config);
/// Inverse of to_json; keys absent from `j` keep their defaults. Throws ConfigError on a wrong type
/// or an unknown key (naming it).
SimConfig sim_config_from_json(const nlohmann::json& j);
/// Reads and validates a JSON config file (nesting bounded like a sidecar's). InputError naming the
/// file on any problem, including a parameter beyond the limits of validate().
SimConfig read_sim_config(const std::string& path);
/// The same from the file's text (`source` names it in errors).
SimConfig sim_config_from_text(const std::string& text, const std::string& source);

}  // namespace hapticloc::sim
