name: tune_npfg
description: >
  `harness tune npfg` (docs/tuning.md): NPFG period x damping on the training scenarios of
  scenarios/tuning/ (lines, circles, boxes, Dubins; calm and windy), one seed. 7 periods x
  5 dampings x 8 scenarios = 280 runs. The grid must hold PX4's defaults (10 s, 0.7): the
  objective is relative to them.
scenarios:
  - tuning/tune_line_calm
  - tuning/tune_line_wind
  - tuning/tune_circle_calm
  - tuning/tune_circle_wind
  - tuning/tune_box_calm
  - tuning/tune_box_wind
  - tuning/tune_dubins_calm
  - tuning/tune_dubins_wind
controllers: [npfg]
grid:
  guidance.npfg.period_s: [5, 6, 7, 8, 10, 12, 15]
  guidance.npfg.damping: [0.5, 0.6, 0.7, 0.8, 0.9]
seeds: [1]
keep: metrics
