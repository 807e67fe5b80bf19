name: estimate_error
description: >
  A constant error added to the wind that guidance is given (magnitude 0-4 m/s, pointing
  toward 8 directions) on the 8 m/s crosswind line and the calm 60 m circle, 3 seeds, with
  every controller listed. (1 + 3 x 8) errors x 3 seeds x 2 missions x 3 controllers = 450
  runs.
scenarios: [examples/line_crosswind, examples/circle_calm]
controllers: [nmpc, l1, npfg]
grid:
  estimation.wind_error_ne_mps: {polar: {magnitude: [0, 1, 2, 4], toward_deg: [0, 45, 90, 135, 180, 225, 270, 315]}}
seeds: [1, 2, 3]
keep: metrics
