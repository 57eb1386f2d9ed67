# Pair, aerodynamics, wind, contact and solver defaults. value / unit / source as in the leaf files.
mu: {value: 1.0, unit: "1", source: paper, note: "mass factor of the artificial leaf (Eq. 7)"}
kappa: {value: 1.0, unit: "1", source: paper, note: "stiffness factor of the artificial leaf (Eq. 7)"}
gravity_mps2: {value: 9.806, unit: m/s^2, source: paper}
start: {value: equilibrium, unit: "-", source: notes-inferred, note: "'equilibrium' = static rest of the pair without wind; 'unloaded' = both at phi0"}
aero:
  rho_kg_m3: {value: 1.22, unit: kg/m^3, source: paper, note: "Eq. 2"}
  model: {value: sine, unit: "-", source: notes-inferred, note: "'sine': CN = CN90 sin(psi) (Ortiz: CD/CL = tan psi); 'kpkv': Kp/Kv below alpha_m"}
  cn90: {value: 1.45, unit: "1", source: calibrated, note: "flat plate 1.17-1.2 (Hoerner) .. 1.6 (notes sect. 2); 4/5 statements hold for 1.3-1.6 at E_PET 3.75 GPa (docs/model.md)"}
  kv: {value: 3.14159265, unit: "1", source: notes-inferred, note: "Lamar side-edge suction ~pi for AR <= 1"}
  alpha_m_deg: {value: 40.0, unit: deg, source: notes-inferred, note: "Kp/Kv range limit (Torres & Mueller)"}
  moment_arm: {value: paper, unit: "-", source: paper, note: "'paper' = l (Eq. 2), 'exact' = l + lP cos(phi - thetaE)"}
wind:
  speed_mps: {value: 6.0, unit: m/s, source: paper, note: "U; sweep uses 4,5,6,8,10"}
  gust_amplitude: {value: 0.2, unit: "1", source: paper, note: "Eq. 8"}
  gust_period_s: {value: 2.0, unit: s, source: paper, note: "T_U in Eq. 8"}
  psi_convention: {value: leaf_frame, unit: "-", source: calibrated, note: "'leaf_frame': flow keeps psi0 to the current lamina (notes sect. 10); 'fixed': direction fixed at t = 0 (notes sect. 3 option 1)"}
  wind_from: {value: tip, unit: "-", source: notes-inferred, note: "'tip' (downstream hinge, can flip) or 'stem'"}
  direction_rad: {value: null, unit: rad, source: notes-inferred, note: "explicit shared direction of travel of the air (fixed convention only); null = per leaf from psi0"}
  turbulence_intensity: {value: 0.0, unit: "1", source: notes-inferred, note: "sigma_u / U of free-stream turbulence on top of Eq. 8 (leaf_sim.turbulence); 0 = the paper's deterministic wind; the paper gives no value (a fan-driven tunnel: typically 0.01-0.1)"}
  turbulence_length_scale_m: {value: 0.2, unit: m, source: notes-inferred, note: "integral length scale L (S(0) = 4 sigma^2 L/U); not in the paper; of the order of the fan/nozzle size of a lab tunnel"}
  turbulence_spectrum: {value: von_karman, unit: "-", source: notes-inferred, note: "'von_karman' or 'kaimal' (IEC 61400-1 form with the same L)"}
  turbulence_cutoff_hz: {value: 50.0, unit: Hz, source: notes-inferred, note: "highest resolved frequency: above the 3-7 Hz leaf modes and the ~20 Hz second lamina mode; smaller eddies average out over a 0.1 m lamina (U/L_lamina ~ 30-80 Hz)"}
  turbulence_modes: {value: 64, unit: "-", source: calibrated, note: "cosines, log-spaced 1e-3 Hz..cutoff (band variance exact; cost 64 cos per RHS call)"}
  turbulence_seed: {value: 0, unit: "-", source: notes-inferred, note: "seed of the frequencies and phases: same seed, same signal"}
contact:
  enabled: {value: true, unit: "-", source: paper}
  kc_nm_per_rad: {value: 2.0, unit: N m/rad, source: notes-inferred, note: "~1e3 x Kt_A (notes sect. 4)"}
  damping_ratio: {value: 0.5, unit: "1", source: notes-inferred, note: "cc = 2 zeta sqrt(kc J_A J_N / (J_A + J_N))"}
solver:
  rtol: {value: 1.0e-6, unit: "1", source: calibrated, note: "Dormand-Prince 5(4); max |dphi| ~1e-6 rad vs Radau rtol 1e-6 (bench/model.py)"}
  atol: {value: 1.0e-8, unit: rad, source: calibrated}
  max_step_s: {value: 5.0e-3, unit: s, source: calibrated, note: "in contact the step is stability-limited to ~1.5 ms anyway (notes sect. 4: ~1e-3 s)"}
  output_dt_s: {value: 1.0e-3, unit: s, source: calibrated, note: "sample interval of simulate()"}
