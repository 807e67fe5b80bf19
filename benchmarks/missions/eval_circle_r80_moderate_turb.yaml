name: eval_circle_r80_moderate_turb
description: Clockwise loiter R = 80 m in a 3 m/s wind from 45 deg with moderate Dryden turbulence. Start 40 m outside heading east.
duration_s: 120
initial: {north_m: 120, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 90}
wind:
  steady: {speed_mps: 3, from_deg: 45}
  turbulence: {model: dryden, severity: moderate}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 80
  direction: cw
metrics: {settle_s: 30}
