name: tune_line_calm
description: >
  Baseline tuning (training set, docs/tuning.md): a line toward east-north-east in still
  air, started 45 m left of it on a crossing heading, 100 s.
duration_s: 100
initial: {north_m: 45, east_m: -20, alt_m: 100, airspeed_mps: 14, heading_deg: 100}
mission:
  type: line
  start_m: [0, 0]
  end_m: [650, 1500]
guidance: {controller: l1}
metrics: {settle_s: 35}
