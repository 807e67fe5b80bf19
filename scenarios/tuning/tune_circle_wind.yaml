name: tune_circle_wind
description: >
  Baseline tuning (training set, docs/tuning.md): a clockwise loiter of radius 90 m in a
  5 m/s wind from 200 deg with light Dryden turbulence, started inside the circle, 120 s.
duration_s: 120
initial: {north_m: 30, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 45}
wind:
  steady: {speed_mps: 5, from_deg: 200}
  turbulence: {model: dryden, severity: light}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 90
  direction: cw
guidance: {controller: l1}
metrics: {settle_s: 30}
