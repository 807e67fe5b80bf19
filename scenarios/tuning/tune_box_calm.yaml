name: tune_box_calm
description: >
  Baseline tuning (training set, docs/tuning.md): a clockwise rounded rectangle
  400 m x 240 m with 70 m corners in still air, started 40 m outside its west leg, 150 s.
duration_s: 150
initial: {north_m: -100, east_m: -110, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
mission:
  type: box
  center_m: [50, 50]
  size_m: [400, 240]
  turn_radius_m: 70
  direction: cw
guidance: {controller: l1}
metrics: {settle_s: 30}
