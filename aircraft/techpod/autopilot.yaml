# Inner-loop gains for the JSBSim Techpod (controllers/autopilot). PX4 structure
# (TECS, fw_att_control, fw_rate_control); values tuned for this model, see aircraft/techpod/README.md.
trim_airspeed_mps: 14.0
stall_airspeed_mps: 9.0
bank_rate_limit_dps: 240.0
roll:
  time_constant_s: 0.4
  rate: {p: 0.3, i: 1.0, ff: 0.65, i_max: 0.2, rate_max_dps: 90.0}
pitch:
  time_constant_s: 0.4
  rate: {p: 0.25, i: 0.2, ff: 0.3, i_max: 0.4, rate_max_dps: 60.0}
yaw:
  rate: {p: 0.4, i: 0.0, ff: 0.3, i_max: 0.2, rate_max_dps: 60.0}
  lat_accel_p: 0.05
  lat_accel_i: 0.1
  lat_accel_i_max: 0.8
  aileron_to_rudder: -0.5
tecs:
  alt_time_constant_s: 3.0
  speed_time_constant_s: 3.0
  climb_max_mps: 3.0
  sink_max_mps: 3.0
  throttle_min: 0.0
  throttle_max: 1.0
  throttle_time_constant_s: 0.1
  throttle_damping: 0.5
  throttle_integrator: 0.1
  pitch_damping: 0.1
  pitch_integrator: 0.2
  pitch_ff: 1.0
  pitch_min_deg: -30.0
  pitch_max_deg: 25.0
  speed_weight: 1.0
  roll_throttle_comp: 5.0
  ste_rate_per_throttle: 50.0
  airspeed_min_mps: 10.0
