name: loiter_strong_wind_model
description: >
  The paper's simulation study as the paper ran it: the NMPC's own model as the plant
  (kinematics + the paper's identified roll model mu_ddot = 13.48 mu_r - 6.577 mu_dot
  - 13.97 mu), the paper's printed simulation weights, clockwise loiter R = 60 m, start
  100 m north heading north, airspeed 14 m/s, wind 10 m/s toward the west, 50 s, bank
  limit 35 deg. The reproduction varies the horizon (40, 80) and the plan-change penalty.
duration_s: 50
plant: kinematic
roll_model: {b0: 13.48, a1: 6.577, a0: 13.97}
initial: {north_m: 100, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
setpoints: {airspeed_mps: 14, alt_m: 100}
wind:
  steady: {north_mps: 0, east_mps: -10, down_mps: 0}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 60
  direction: cw
guidance:
  controller: nmpc
  rate_hz: 20
  bank_limit_deg: 35
  nmpc: {horizon: 40, dt_s: 0.1, deviation_penalty: true, weights_preset: paper_table, offset_free: false}
metrics: {settle_s: 20}
