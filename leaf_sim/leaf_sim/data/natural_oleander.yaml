# Nerium oleander leaf (the natural leaf, subscript N). Every value: value, unit, source.
# source: paper = Meder, Naselli & Mazzolai 2022 main text; notes-inferred = reference/model_notes.md
# (marked INFERRED there); calibrated = chosen in docs/model.md to reproduce Fig. 6 statements.
name: natural
mass_kg: {value: 1.2e-3, unit: kg, source: notes-inferred, note: "notes sect. 1/6: m_l 1.1-1.4 g from safety factor; 0.0026 m2 x 0.45 mm x 1000 kg/m3"}
lever_m: {value: 0.065, unit: m, source: notes-inferred, note: "l = half lamina length 0.13 m / 2 (notes sect. 8)"}
petiole_chord_m: {value: 0.005, unit: m, source: calibrated, note: "lP; notes sect. 8/10: 5 mm gives ~5 Hz with d = 3 mm (range 3-10 mm, VicFlora)"}
lamina_length_m: {value: 0.13, unit: m, source: paper, note: "0.13 x 0.02 m leaf"}
lamina_width_m: {value: 0.02, unit: m, source: paper}
area_m2: {value: 0.0026, unit: m^2, source: paper, note: "S = 0.13 x 0.02 m (drag check)"}
damping_ratio: {value: 0.10, unit: "1", source: notes-inferred, note: "zeta_N ~ 0.1 (notes sect. 8); R = 2 zeta sqrt(K_eff Jt)"}
petiole:
  kind: natural
  d_m: {value: 3.0e-3, unit: m, source: notes-inferred, note: "semicircle diameter from tau_U = 0.74 MPa and m_add 150-450 g (notes sect. 1)"}
  e_pa: {value: 20.0e+6, unit: Pa, source: paper, note: "E = 20 MPa after Ciupak et al. 2019"}
  orientation: {value: vertical_to_horizontal, unit: "-", source: calibrated, note: "arc orientation MISSING in the paper; notes sect. 10: vertical-to-horizontal keeps A resting on N"}
# Lumped stiffness and theta_E(phi) used when the beam solver (leaf_sim.petiole) is not available
# or stiffness_source is 'table'. Quarter arc vertical->horizontal: phi0 = 45 deg, thetaE0 = 0,
# dthetaE/dphi ~ 1.9 (notes sect. 5/8).
stiffness_source: {value: petiole, unit: "-", source: calibrated, note: "'petiole' = NMSA beam solver, 'table' = the values below"}
kt_nm_per_rad: {value: 3.7e-3, unit: N m/rad, source: notes-inferred, note: "notes sect. 8, d = 3 mm, lP = 5 mm"}
theta_e:
  phi0_rad: {value: 0.7853981634, unit: rad, source: notes-inferred, note: "unloaded chord angle of a vertical->horizontal quarter arc"}
  coeffs: {value: [0.0, 1.9, 0.0, 0.0], unit: "rad, -, 1/rad, 1/rad^2", source: notes-inferred, note: "thetaE = sum c_k (phi - phi0)^k"}
  range_rad: {value: [-0.6, 1.6], unit: rad, source: notes-inferred, note: "polynomial used inside, linear extrapolation outside"}
psi0_deg: {value: 6.0, unit: deg, source: paper, note: "initial angle between leaf and flow, psi0_N"}
# Lamina bending (lamina_model: flexible; leaf_sim.laminate, docs/model.md "Flexible laminae").
lamina:
  width_m: {value: 0.020, unit: m, source: paper, note: "0.13 x 0.02 m leaf (drag check)"}
  tip_length_m: {value: 0.0, unit: m, source: paper, note: "the paper's rectangle S = 0.13 x 0.02 m"}
  ei_nm2: {value: 2.5e-4, unit: N m^2, source: inferred, note: "no thickness or modulus in the paper; carried by the midrib (issue 16: order 2.5e-4, first mode ~5.5 Hz); blade-only 0.3-0.5 mm at 50-300 MPa would sag wL3/EI 3-88. Identify it from a drop test: drop_test --fit-lamina"}
  damping_ratio: {value: 0.10, unit: "1", source: notes-inferred, note: "as the petiole's zeta_N (notes sect. 8)"}
# The flexible model's own petiole (lamina_model: flexible only; the rigid model never reads
# this): fitted so that the flexible drop (lamina bending, distributed inertia) matches the
# frequency and log decrement of the Fig. 5 drop (docs/model.md, leaf_sim.flex_calibration).
flexible_calibration:
  d_m:
    value: 0.00429795
    unit: m
    source: 'fitted: Fig. 5 drop test, flexible model, ros2 run leaf_sim drop_test --leaf natural --lamina
      flexible --calibrate'
    note: matches the frequency and log decrement of the rigid model's Fig. 5 drop (packaged parameters,
      3 s); 3 hinges; flexible drop 4.641 Hz (record 4.641 Hz, uncalibrated 3.445 Hz); sensitivity 6.62e-05
      m per 1 % of the record's frequency
  damping_nms_per_rad:
    value: 0.000189111
    unit: N m s/rad
    source: 'fitted: Fig. 5 drop test, flexible model, ros2 run leaf_sim drop_test --leaf natural --lamina
      flexible --calibrate'
    note: matches the frequency and log decrement of the rigid model's Fig. 5 drop (packaged parameters,
      3 s); 3 hinges; flexible drop 4.641 Hz (record 4.641 Hz, uncalibrated 3.445 Hz); sensitivity 3.44e-06
      N m s/rad per 1 % of its log decrement
