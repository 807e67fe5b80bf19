name: tune_box_wind
description: >
  Baseline tuning (training set, docs/tuning.md): a counter-clockwise rounded rectangle
  260 m x 360 m with 65 m corners in a 6 m/s wind from 45 deg, started near its east leg,
  150 s.
duration_s: 150
initial: {north_m: -60, east_m: 200, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
wind:
  steady: {speed_mps: 6, from_deg: 45}
mission:
  type: box
  center_m: [0, 0]
  size_m: [260, 360]
  turn_radius_m: 65
  direction: ccw
guidance: {controller: l1}
metrics: {settle_s: 30}
