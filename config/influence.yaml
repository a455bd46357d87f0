# Defaults of tref6_ros.influence, their single source: tref6_ros/influence/defaults.py
# reads this file once at import (a copy under $TREF6_CONFIG_DIR is read instead).
influence:
  method: tref6                  # paper | random_init | triangulation | cosine | quadratic | tref6
  parameterization: time         # time | arc_length (real demonstrations: arc_length)
  differentiation:               # default per method when not given
    tref6: auto                  # Savitzky-Golay over window_time; exact second differences at 10 Hz
    baselines: gradient          # np.gradient twice, as the published tables
  smoothing: 0.0                 # Gaussian std in samples before differentiating (authors: 2 on real demos)
  savgol_window: 9               # samples, odd (differentiation: savgol)
  savgol_order: 3
  window_time: 0.3               # seconds (differentiation: auto, parameterization: time)
  window_length: 0.005           # metres of path (differentiation: auto, parameterization: arc_length); the least window: noisy recordings get a longer one, chosen from their measured noise
  max_uncertainty: 0.02          # m; an estimate whose point uncertainty (sqrt trace covariance) exceeds this is flagged (null: never)
  tref6:
    magnitude: auto              # power_law | none (purely directional) | auto (power_law in time, none in arc length)
    core_radius: null            # absolute; null -> core_radius_ratio * spread of the samples
    core_radius_ratio: 1.0e-3
    kappa_min: 1.0e-3            # kappa = 1 / sigma, sigma = direction-noise scale
    kappa_max: 1.0e+6
    max_iter: 50
    tol: 1.0e-10
    min_accel_ratio: 1.0e-6      # samples with |a| <= this * max |a| carry no direction
    scan: auto                   # second Newton start from a likelihood scan: true | false | auto (sigma > 0.6)
    prior_scale: 10.0            # Gaussian prior on the point, std in units of the path spread
    noise: auto                  # proportional | additive (kappa_t ~ |a_t|) | curvature (tremor on curvature) | auto (time: proportional, refit if the residuals say additive; arc length: curvature)
  detect_switches:
    max_switches: 3
    min_segment: 10              # acceleration samples
    penalty: 2.0                 # multiplier of the BIC penalty per switch
    stride: 5                    # samples, first search grid
    magnitude: none              # segment costs use the directional likelihood
