name: eval_box_wind_turn90
description: Clockwise rounded rectangle 300 m x 200 m, 60 m corners; the 6 m/s wind turns by 90 degrees at once at 70 s (from the north to from the east, an 8.5 m/s change of the wind vector). Start 30 m before the west leg, 20 m outside it.
duration_s: 160
initial: {north_m: -120, east_m: -120, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
wind:
  steady: {speed_mps: 6, from_deg: 0}
  schedule:
    - {at_s: 70, steady: {speed_mps: 6, from_deg: 90}}
mission:
  type: box
  center_m: [0, 0]
  size_m: [300, 200]
  turn_radius_m: 60
  direction: cw
metrics: {settle_s: 30}
