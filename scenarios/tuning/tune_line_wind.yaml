name: tune_line_wind
description: >
  Baseline tuning (training set, docs/tuning.md): a line toward the south-west in a 7 m/s
  quartering wind from 300 deg, started 30 m off it, 100 s.
duration_s: 100
initial: {north_m: -10, east_m: 30, alt_m: 100, airspeed_mps: 14, heading_deg: 200}
wind:
  steady: {speed_mps: 7, from_deg: 300}
mission:
  type: line
  start_m: [0, 0]
  end_m: [-1000, -900]
guidance: {controller: l1}
metrics: {settle_s: 35}
