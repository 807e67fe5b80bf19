name: tune_nmpc
description: >
  `harness tune nmpc` (docs/tuning.md): the NMPC's tracking_weight_scale (factor on the
  cross-track and course weights against the bank weights) x disturbance_tau_s (time
  constant of the offset-free disturbance estimate) on the training scenarios of
  scenarios/tuning/ (lines, circles, boxes, Dubins; calm and windy), one seed. 4 scales x
  4 time constants x 8 scenarios = 128 runs. The grid must hold the NmpcSettings defaults
  (1, 0.025 s today): the objective is relative to them.
scenarios:
  - tuning/tune_line_calm
  - tuning/tune_line_wind
  - tuning/tune_circle_calm
  - tuning/tune_circle_wind
  - tuning/tune_box_calm
  - tuning/tune_box_wind
  - tuning/tune_dubins_calm
  - tuning/tune_dubins_wind
controllers: [nmpc]
grid:
  guidance.nmpc.tracking_weight_scale: [0.5, 1, 2, 4]
  guidance.nmpc.disturbance_tau_s: [0.025, 0.05, 0.1, 0.2]
seeds: [1]
keep: metrics
