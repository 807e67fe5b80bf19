name: tune_pure_pursuit
description: >
  `harness tune pure_pursuit`: the lookahead distance x the gain of the pure-pursuit law on
  the harness's training scenarios (scenarios/tuning/), one seed. 6 lookaheads x 4 gains x
  8 scenarios = 192 runs. The grid holds the defaults (40 m, 1): the objective is relative
  to them.
scenarios:
  - tuning/tune_line_calm
  - tuning/tune_line_wind
  - tuning/tune_circle_calm
  - tuning/tune_circle_wind
  - tuning/tune_box_calm
  - tuning/tune_box_wind
  - tuning/tune_dubins_calm
  - tuning/tune_dubins_wind
controllers: [pure_pursuit]
grid:
  guidance.pure_pursuit.lookahead_m: [20, 30, 40, 50, 60, 80]
  guidance.pure_pursuit.gain: [0.7, 0.85, 1.0, 1.2]
seeds: [1]
keep: metrics
