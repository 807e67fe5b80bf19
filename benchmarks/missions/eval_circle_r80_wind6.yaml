name: eval_circle_r80_wind6
description: Clockwise loiter R = 80 m in a 6 m/s wind from 250 deg, start 40 m outside the circle heading east (the tangent there).
duration_s: 120
initial: {north_m: 120, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 90}
wind:
  steady: {speed_mps: 6, from_deg: 250}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 80
  direction: cw
metrics: {settle_s: 30}
