name: wind_rose
description: >
  Steady wind 0-12 m/s from 8 directions, 3 turbulence seeds (light Dryden turbulence), on
  the paper's strong-wind loiter (R = 60 m, 14 m/s) and the 300 m x 200 m box, with every
  controller listed. 4 speeds x 8 directions x 3 seeds x 2 missions x 3 controllers = 576
  combinations; the zero-speed directions are one calm flight, flown once: 450 runs.
scenarios: [paper/loiter_strong_wind, examples/box]
controllers: [nmpc, l1, npfg]
set:
  wind.steady: {speed_mps: 0, from_deg: 0}          # the grid below sets both
  wind.turbulence: {model: dryden, severity: light}
grid:
  wind.steady.speed_mps: [0, 4, 8, 12]
  wind.steady.from_deg: [0, 45, 90, 135, 180, 225, 270, 315]
seeds: [1, 2, 3]
keep: metrics
