name: eval_circle_r40_wind4
description: Clockwise loiter R = 40 m in a 4 m/s wind from 120 deg (downwind the circle needs about 42 deg of bank, beyond the 35 deg limit). Start 20 m outside heading east.
duration_s: 90
initial: {north_m: 60, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 90}
wind:
  steady: {speed_mps: 4, from_deg: 120}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 40
  direction: cw
metrics: {settle_s: 30}
