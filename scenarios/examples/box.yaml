name: box
description: Clockwise rounded rectangle 300 m x 200 m with 50 m corner turns (flyable within 35 deg downwind in the 3 m/s wind), light wind.
duration_s: 90
initial: {north_m: -100, east_m: -120, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
wind:
  steady: {speed_mps: 3, from_deg: 240}
mission:
  type: box
  center_m: [0, 0]
  size_m: [300, 200]
  turn_radius_m: 50
  direction: cw
guidance: {controller: l1}
metrics: {settle_s: 20}
