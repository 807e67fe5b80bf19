name: tune_circle_calm
description: >
  Baseline tuning (training set, docs/tuning.md): a counter-clockwise loiter of radius
  80 m in still air, started 150 m east of the centre heading south, 90 s.
duration_s: 90
initial: {north_m: 100, east_m: 100, alt_m: 100, airspeed_mps: 14, heading_deg: 180}
mission:
  type: circle
  center_m: [100, -50]
  radius_m: 80
  direction: ccw
guidance: {controller: l1}
metrics: {settle_s: 30}
