name: eval_circle_r40_calm
description: Clockwise loiter R = 40 m in still air. Start 20 m outside heading east (the tangent there).
duration_s: 90
initial: {north_m: 60, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 90}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 40
  direction: cw
metrics: {settle_s: 30}
