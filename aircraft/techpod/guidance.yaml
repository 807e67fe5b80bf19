# Tuned guidance gains of this aircraft, written by `harness tune` (docs/tuning.md).
# Scenarios that do not set guidance.<controller>.period_s/damping (nmpc: tracking_weight_scale/
# disturbance_tau_s) fly these values unless guidance.baseline_gains is px4. Each section's
# `tuning` entry records how they were found.
l1:
  period_s: 14.0
  damping: 0.8
  tuning:
    date_utc: '2026-12-15T04:45:19Z'
    commit: 57e4569
    objective: J = mean over the training runs (scenario, seed) of s / s_px4, where s = xtrack_rms_settled_m
      + 0.25 * xtrack_max_settled_m + 1 m/deg * bank_ref_step_mean_deg (metres, from each run's metrics.json)
      and s_px4 is the score of PX4's default gains on the same scenario and seed; PX4's defaults score
      1, lower is better; a candidate with a failed run is not eligible
    objective_value: 0.8546512261224655
    px4_default:
      period_s: 20.0
      damping: 0.75
      objective_value: 1.0
    grid:
      period_s:
      - 8.0
      - 10.0
      - 12.0
      - 14.0
      - 16.0
      - 18.0
      - 20.0
      - 22.0
      - 25.0
      damping:
      - 0.6
      - 0.7
      - 0.75
      - 0.8
      - 0.9
    training:
    - tune_line_calm
    - tune_line_wind
    - tune_circle_calm
    - tune_circle_wind
    - tune_box_calm
    - tune_box_wind
    - tune_dubins_calm
    - tune_dubins_wind
    seeds:
    - 1
    campaign: tune_l1
    choice_rule: the candidates within 1 % of the least J count as equally good (one sensor-noise seed
      moves J about that much); PX4's defaults stay when they are among them, otherwise the longest period
      is chosen, then the least J
    runs: 360
    failed_runs: 0
    wall_time_s: 533.2
npfg:
  period_s: 10.0
  damping: 0.7
  tuning:
    date_utc: '2026-12-15T04:36:07Z'
    commit: 57e4569
    objective: J = mean over the training runs (scenario, seed) of s / s_px4, where s = xtrack_rms_settled_m
      + 0.25 * xtrack_max_settled_m + 1 m/deg * bank_ref_step_mean_deg (metres, from each run's metrics.json)
      and s_px4 is the score of PX4's default gains on the same scenario and seed; PX4's defaults score
      1, lower is better; a candidate with a failed run is not eligible
    objective_value: 1.0
    px4_default:
      period_s: 10.0
      damping: 0.7
      objective_value: 1.0
    grid:
      period_s:
      - 5.0
      - 6.0
      - 7.0
      - 8.0
      - 10.0
      - 12.0
      - 15.0
      damping:
      - 0.5
      - 0.6
      - 0.7
      - 0.8
      - 0.9
    training:
    - tune_line_calm
    - tune_line_wind
    - tune_circle_calm
    - tune_circle_wind
    - tune_box_calm
    - tune_box_wind
    - tune_dubins_calm
    - tune_dubins_wind
    seeds:
    - 1
    campaign: tune_npfg
    choice_rule: the candidates within 1 % of the least J count as equally good (one sensor-noise seed
      moves J about that much); PX4's defaults stay when they are among them, otherwise the longest period
      is chosen, then the least J
    runs: 280
    failed_runs: 0
    wall_time_s: 372.0
nmpc:
  tracking_weight_scale: 1.0
  disturbance_tau_s: 0.025
  tuning:
    date_utc: '2026-12-25T16:17:02Z'
    commit: 3f3a9e7
    objective: J = mean over the training runs (scenario, seed) of s / s_px4, where s = xtrack_rms_settled_m
      + 0.25 * xtrack_max_settled_m + 1 m/deg * bank_ref_step_mean_deg (metres, from each run's metrics.json)
      and s_px4 is the score of the reference defaults (PX4's for l1/npfg, the NmpcSettings defaults for
      nmpc) on the same scenario and seed; they score 1, lower is better; a candidate with a failed run
      is not eligible
    objective_value: 1.0
    px4_default:
      tracking_weight_scale: 1.0
      disturbance_tau_s: 0.025
      objective_value: 1.0
    grid:
      tracking_weight_scale:
      - 0.5
      - 1.0
      - 2.0
      - 4.0
      disturbance_tau_s:
      - 0.025
      - 0.05
      - 0.1
      - 0.2
    training:
    - tune_line_calm
    - tune_line_wind
    - tune_circle_calm
    - tune_circle_wind
    - tune_box_calm
    - tune_box_wind
    - tune_dubins_calm
    - tune_dubins_wind
    seeds:
    - 1
    campaign: tune_nmpc
    choice_rule: the candidates within 1 % of the least J count as equally good (one sensor-noise seed
      moves J about that much); the NmpcSettings defaults stay when they are among them, otherwise the
      smallest tracking_weight_scale is chosen, then the largest disturbance_tau_s, then the least J
    runs: 128
    failed_runs: 0
    wall_time_s: 389.3
