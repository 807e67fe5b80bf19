name: tune_l1
description: >
  `harness tune l1` (docs/tuning.md): L1 period x damping on the training scenarios of
  scenarios/tuning/ (lines, circles, boxes, Dubins; calm and windy), one seed. 9 periods x
  5 dampings x 8 scenarios = 360 runs. The grid must hold PX4's defaults (20 s, 0.75):
  the objective is relative to them.
scenarios:
  - tuning/tune_line_calm
  - tuning/tune_line_wind
  - tuning/tune_circle_calm
  - tuning/tune_circle_wind
  - tuning/tune_box_calm
  - tuning/tune_box_wind
  - tuning/tune_dubins_calm
  - tuning/tune_dubins_wind
controllers: [l1]
grid:
  guidance.l1.period_s: [8, 10, 12, 14, 16, 18, 20, 22, 25]
  guidance.l1.damping: [0.6, 0.7, 0.75, 0.8, 0.9]
seeds: [1]
keep: metrics
