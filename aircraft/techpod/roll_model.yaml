# closed-loop roll model mu_r -> mu: b0 / (s^2 + a1 s + a0), written by harness sysid
b0: 18.254189018580565
a1: 8.021183394522948
a0: 17.23642307577823
sample_time_s: 0.05
fit_percent: 90.53467948675353
fit_est_percent: 91.08548505934694
omega_n_rps: 4.151677140117982
zeta: 0.9660172412027929
dc_gain: 1.0590473985424833
delay_s: 0.0
check_fit_percent: 68.71823766930355
method: output-error least squares on the ZOH-discretised continuous model
arx:
  na: 4
  nb: 2
  nk: 1
  a: [-3.198542999234365, 3.929595431281862, -2.2267101041343436, 0.4969401687163823]
  b: [0.026347428033606526, -0.025062277988002913]
  sample_time_s: 0.05
  fit_est: 94.59797692614629
  fit_val: 94.50333539232805
orders_tried:
- {na: 1, nb: 1, nk: 0, n_params: 2, fit_est: 75.31894228940126, fit_val: 72.50405872904231,
  stable: true}
- {na: 1, nb: 1, nk: 1, n_params: 2, fit_est: 82.90932103076875, fit_val: 81.11698106759786,
  stable: true}
- {na: 1, nb: 1, nk: 2, n_params: 2, fit_est: 89.9621945878957, fit_val: 89.27343687327797,
  stable: true}
- {na: 1, nb: 1, nk: 3, n_params: 2, fit_est: 91.7767171999493, fit_val: 91.01303913568253,
  stable: true}
- {na: 1, nb: 2, nk: 0, n_params: 3, fit_est: 87.47871374232848, fit_val: 86.15125420517124,
  stable: true}
- {na: 1, nb: 2, nk: 1, n_params: 3, fit_est: 91.06120031997537, fit_val: 90.40221435687057,
  stable: true}
- {na: 1, nb: 2, nk: 2, n_params: 3, fit_est: 92.58497438038299, fit_val: 92.22318567005497,
  stable: true}
- {na: 1, nb: 2, nk: 3, n_params: 3, fit_est: 91.86836392551534, fit_val: 91.18415506351324,
  stable: true}
- {na: 1, nb: 3, nk: 0, n_params: 4, fit_est: 91.06161136370834, fit_val: 90.40070946304635,
  stable: true}
- {na: 1, nb: 3, nk: 1, n_params: 4, fit_est: 92.65316517833713, fit_val: 92.34472743938127,
  stable: true}
- {na: 1, nb: 3, nk: 2, n_params: 4, fit_est: 92.89167375484182, fit_val: 92.5936573643457,
  stable: true}
- {na: 1, nb: 3, nk: 3, n_params: 4, fit_est: 91.87335206526751, fit_val: 91.18822411077663,
  stable: true}
- {na: 1, nb: 4, nk: 0, n_params: 5, fit_est: 92.65333407238742, fit_val: 92.34662186910488,
  stable: true}
- {na: 1, nb: 4, nk: 1, n_params: 5, fit_est: 92.9709322159792, fit_val: 92.73632466660447,
  stable: true}
- {na: 1, nb: 4, nk: 2, n_params: 5, fit_est: 92.90217226766069, fit_val: 92.60607780953912,
  stable: true}
- {na: 1, nb: 4, nk: 3, n_params: 5, fit_est: 91.88127137781788, fit_val: 91.19727838383534,
  stable: true}
- {na: 2, nb: 1, nk: 0, n_params: 3, fit_est: 90.13349446330487, fit_val: 89.34929798110805,
  stable: true}
- {na: 2, nb: 1, nk: 1, n_params: 3, fit_est: 92.10994376545281, fit_val: 91.78315196232447,
  stable: true}
- {na: 2, nb: 1, nk: 2, n_params: 3, fit_est: 92.84961372129685, fit_val: 92.55996550505427,
  stable: true}
- {na: 2, nb: 1, nk: 3, n_params: 3, fit_est: 91.86034039826848, fit_val: 91.15234345357612,
  stable: true}
- {na: 2, nb: 2, nk: 0, n_params: 4, fit_est: 92.5462991606012, fit_val: 92.21863907063721,
  stable: true}
- {na: 2, nb: 2, nk: 1, n_params: 4, fit_est: 92.86792315599851, fit_val: 92.61009912588798,
  stable: true}
- {na: 2, nb: 2, nk: 2, n_params: 4, fit_est: 92.86851943279258, fit_val: 92.56626682207009,
  stable: true}
- {na: 2, nb: 2, nk: 3, n_params: 4, fit_est: 65.78250110522848, fit_val: 62.7906783318454,
  stable: true}
- {na: 2, nb: 3, nk: 0, n_params: 5, fit_est: 92.87504500600177, fit_val: 92.62923747395374,
  stable: true}
- {na: 2, nb: 3, nk: 1, n_params: 5, fit_est: 92.95910456636508, fit_val: 92.72506960923083,
  stable: true}
- {na: 2, nb: 3, nk: 2, n_params: 5, fit_est: 92.89979099489935, fit_val: 92.60307188527032,
  stable: true}
- {na: 2, nb: 3, nk: 3, n_params: 5, fit_est: null, fit_val: null, stable: false}
- {na: 2, nb: 4, nk: 0, n_params: 6, fit_est: 92.96005548992702, fit_val: 92.73041376996306,
  stable: true}
- {na: 2, nb: 4, nk: 1, n_params: 6, fit_est: 92.98051728667956, fit_val: 92.7487422125308,
  stable: true}
- {na: 2, nb: 4, nk: 2, n_params: 6, fit_est: 88.93419220303652, fit_val: 87.8358934198951,
  stable: true}
- {na: 2, nb: 4, nk: 3, n_params: 6, fit_est: null, fit_val: null, stable: false}
- {na: 3, nb: 1, nk: 0, n_params: 4, fit_est: 91.69744388270988, fit_val: 91.30887685149509,
  stable: true}
- {na: 3, nb: 1, nk: 1, n_params: 4, fit_est: 92.73022221086944, fit_val: 92.48913420085381,
  stable: true}
- {na: 3, nb: 1, nk: 2, n_params: 4, fit_est: 92.87901747283975, fit_val: 92.56980082688217,
  stable: true}
- {na: 3, nb: 1, nk: 3, n_params: 4, fit_est: null, fit_val: null, stable: false}
- {na: 3, nb: 2, nk: 0, n_params: 5, fit_est: 92.86196773850986, fit_val: 92.57554652160852,
  stable: true}
- {na: 3, nb: 2, nk: 1, n_params: 5, fit_est: 92.95667238857503, fit_val: 92.70498400520768,
  stable: true}
- {na: 3, nb: 2, nk: 2, n_params: 5, fit_est: 92.84934885385896, fit_val: 92.479882249016,
  stable: true}
- {na: 3, nb: 2, nk: 3, n_params: 5, fit_est: null, fit_val: null, stable: false}
- {na: 3, nb: 3, nk: 0, n_params: 6, fit_est: 92.96005772763367, fit_val: 92.71799431654141,
  stable: true}
- {na: 3, nb: 3, nk: 1, n_params: 6, fit_est: 92.32082243039747, fit_val: 91.85693214678675,
  stable: true}
- {na: 3, nb: 3, nk: 2, n_params: 6, fit_est: 87.63382259768797, fit_val: 86.43458484537554,
  stable: true}
- {na: 3, nb: 3, nk: 3, n_params: 6, fit_est: null, fit_val: null, stable: false}
- {na: 3, nb: 4, nk: 0, n_params: 7, fit_est: 92.30535528395318, fit_val: 91.88512961684255,
  stable: true}
- {na: 3, nb: 4, nk: 1, n_params: 7, fit_est: 91.84316235159496, fit_val: 91.31586611066689,
  stable: true}
- {na: 3, nb: 4, nk: 2, n_params: 7, fit_est: 87.09779342911948, fit_val: 85.92094643910767,
  stable: true}
- {na: 3, nb: 4, nk: 3, n_params: 7, fit_est: null, fit_val: null, stable: false}
- {na: 4, nb: 1, nk: 0, n_params: 5, fit_est: 93.30656656107958, fit_val: 93.24305837475305,
  stable: true}
- {na: 4, nb: 1, nk: 1, n_params: 5, fit_est: 93.14011786163846, fit_val: 92.94999613440297,
  stable: true}
- {na: 4, nb: 1, nk: 2, n_params: 5, fit_est: 92.86217419470356, fit_val: 92.53101524199022,
  stable: true}
- {na: 4, nb: 1, nk: 3, n_params: 5, fit_est: null, fit_val: null, stable: false}
- {na: 4, nb: 2, nk: 0, n_params: 6, fit_est: 93.27457002950582, fit_val: 93.19349094382817,
  stable: true}
- {na: 4, nb: 2, nk: 1, n_params: 6, fit_est: 94.59797692614629, fit_val: 94.50333539232805,
  stable: true}
- {na: 4, nb: 2, nk: 2, n_params: 6, fit_est: 83.16328770185845, fit_val: 81.48327114719487,
  stable: true}
- {na: 4, nb: 2, nk: 3, n_params: 6, fit_est: null, fit_val: null, stable: false}
- {na: 4, nb: 3, nk: 0, n_params: 7, fit_est: 94.62530175218625, fit_val: 94.46779865599446,
  stable: true}
- {na: 4, nb: 3, nk: 1, n_params: 7, fit_est: 93.0645663972613, fit_val: 92.72339824025863,
  stable: true}
- {na: 4, nb: 3, nk: 2, n_params: 7, fit_est: 94.434706366614, fit_val: 94.17505723348958,
  stable: true}
- {na: 4, nb: 3, nk: 3, n_params: 7, fit_est: null, fit_val: null, stable: false}
- {na: 4, nb: 4, nk: 0, n_params: 8, fit_est: 93.10854614719946, fit_val: 92.89052299155543,
  stable: true}
- {na: 4, nb: 4, nk: 1, n_params: 8, fit_est: 93.01610664048782, fit_val: 92.64733932667448,
  stable: true}
- {na: 4, nb: 4, nk: 2, n_params: 8, fit_est: 94.49754554647622, fit_val: 94.249720197591,
  stable: true}
- {na: 4, nb: 4, nk: 3, n_params: 8, fit_est: null, fit_val: null, stable: false}
experiment:
  aircraft: techpod
  airspeed_mps: 14.0
  turbulence: null
  seed: 0
  amplitudes_deg: [5.0, 10.0, 15.0]
  directions: [1, -1]
  unit_durations_s: [0.4, 0.6, 0.8, 1.0]
  check_amplitudes_deg: [30.0]
  check_unit_durations_s: [0.6, 1.0]
  start_s: 1.0
  settle_s: 3.0
  arx_sample_time_s: 0.05
  arx_method: iv
  na_values: [1, 2, 3, 4]
  nb_values: [1, 2, 3, 4]
  nk_values: [0, 1, 2, 3]
  order_tolerance_percent: 1.0
  poor_fit_percent: 80.0
  structure_gap_percent: 5.0
  max_delay_samples: 0
  remove_initial_offset: true
  manoeuvres:
  - {name: a5r_u0p4, role: validation, amplitude_deg: 5.0, unit_s: 0.4, start_s: 1.0,
    duration_s: 5.6, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a5r_u0p6, role: estimation, amplitude_deg: 5.0, unit_s: 0.6, start_s: 1.0,
    duration_s: 6.4, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a5r_u0p8, role: estimation, amplitude_deg: 5.0, unit_s: 0.8, start_s: 1.0,
    duration_s: 7.2, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a5r_u1, role: estimation, amplitude_deg: 5.0, unit_s: 1.0, start_s: 1.0,
    duration_s: 8.0, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a5l_u0p4, role: estimation, amplitude_deg: -5.0, unit_s: 0.4, start_s: 1.0,
    duration_s: 5.6, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a5l_u0p6, role: validation, amplitude_deg: -5.0, unit_s: 0.6, start_s: 1.0,
    duration_s: 6.4, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a5l_u0p8, role: estimation, amplitude_deg: -5.0, unit_s: 0.8, start_s: 1.0,
    duration_s: 7.2, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a5l_u1, role: estimation, amplitude_deg: -5.0, unit_s: 1.0, start_s: 1.0,
    duration_s: 8.0, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a10r_u0p4, role: estimation, amplitude_deg: 10.0, unit_s: 0.4, start_s: 1.0,
    duration_s: 5.6, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a10r_u0p6, role: estimation, amplitude_deg: 10.0, unit_s: 0.6, start_s: 1.0,
    duration_s: 6.4, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a10r_u0p8, role: validation, amplitude_deg: 10.0, unit_s: 0.8, start_s: 1.0,
    duration_s: 7.2, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a10r_u1, role: estimation, amplitude_deg: 10.0, unit_s: 1.0, start_s: 1.0,
    duration_s: 8.0, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a10l_u0p4, role: estimation, amplitude_deg: -10.0, unit_s: 0.4, start_s: 1.0,
    duration_s: 5.6, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a10l_u0p6, role: estimation, amplitude_deg: -10.0, unit_s: 0.6, start_s: 1.0,
    duration_s: 6.4, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a10l_u0p8, role: estimation, amplitude_deg: -10.0, unit_s: 0.8, start_s: 1.0,
    duration_s: 7.2, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a10l_u1, role: validation, amplitude_deg: -10.0, unit_s: 1.0, start_s: 1.0,
    duration_s: 8.0, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a15r_u0p4, role: validation, amplitude_deg: 14.999999999999998, unit_s: 0.4,
    start_s: 1.0, duration_s: 5.6, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a15r_u0p6, role: estimation, amplitude_deg: 14.999999999999998, unit_s: 0.6,
    start_s: 1.0, duration_s: 6.4, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a15r_u0p8, role: estimation, amplitude_deg: 14.999999999999998, unit_s: 0.8,
    start_s: 1.0, duration_s: 7.2, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a15r_u1, role: estimation, amplitude_deg: 14.999999999999998, unit_s: 1.0,
    start_s: 1.0, duration_s: 8.0, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a15l_u0p4, role: estimation, amplitude_deg: -14.999999999999998, unit_s: 0.4,
    start_s: 1.0, duration_s: 5.6, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a15l_u0p6, role: validation, amplitude_deg: -14.999999999999998, unit_s: 0.6,
    start_s: 1.0, duration_s: 6.4, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a15l_u0p8, role: estimation, amplitude_deg: -14.999999999999998, unit_s: 0.8,
    start_s: 1.0, duration_s: 7.2, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a15l_u1, role: estimation, amplitude_deg: -14.999999999999998, unit_s: 1.0,
    start_s: 1.0, duration_s: 8.0, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a30r_u0p6, role: check, amplitude_deg: 29.999999999999996, unit_s: 0.6,
    start_s: 1.0, duration_s: 6.4, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a30r_u1, role: check, amplitude_deg: 29.999999999999996, unit_s: 1.0, start_s: 1.0,
    duration_s: 8.0, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a30l_u0p6, role: check, amplitude_deg: -29.999999999999996, unit_s: 0.6,
    start_s: 1.0, duration_s: 6.4, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
  - {name: a30l_u1, role: check, amplitude_deg: -29.999999999999996, unit_s: 1.0,
    start_s: 1.0, duration_s: 8.0, sample_time_s: 0.016666666666666607, bank_offset_rad: 2.560480642980934e-06}
warnings: ['the data prefer na=4, the NMPC model is 2nd order', 'chosen order at the
    edge of the grid (na): widen the grid', 'beyond the identification amplitudes
    the loop is not linear (roll-rate saturation?): the model fits the 30 deg check
    manoeuvres at 68.7 %']
poor_fit: false
identified_utc: '2026-12-12T05:47:42+00:00'
