# Artificial-leaf prototype (subscript A): 200 um PET / ITO / 500 um silicone, 3 g.
name: artificial
mass_kg: {value: 3.0e-3, unit: kg, source: paper, note: "total weight 3 g"}
lever_m: {value: 0.050, unit: m, source: notes-inferred, note: "blade centroid 50 mm from the blade start (notes sect. 6)"}
petiole_chord_m: {value: 0.010, unit: m, source: paper, note: "NMSA petiole 10 mm"}
lamina_length_m: {value: 0.105, unit: m, source: paper}
lamina_width_m: {value: 0.030, unit: m, source: paper}
area_m2: {value: 0.0030, unit: m^2, source: notes-inferred, note: "blade ~3000 mm2 (notes sect. 6)"}
damping_ratio: {value: 0.07, unit: "1", source: notes-inferred, note: "zeta_A 0.05-0.1 (notes sect. 8); the paper fits R_A by log decrement"}
petiole:
  kind: artificial
  e_pa: {value: 3.75e+9, unit: Pa, source: calibrated, note: "PET 2-5 GPa (notes sect. 6); 3.5-4 GPa keep 4/5 Fig. 6 statements (docs/model.md scan); 3.75 GPa: drop test 3.5 Hz (measured ~3.5 Hz)"}
stiffness_source: {value: petiole, unit: "-", source: calibrated, note: "'petiole' = NMSA beam solver, 'table' = the values below"}
kt_nm_per_rad: {value: 1.65e-3, unit: N m/rad, source: notes-inferred, note: "notes sect. 8 table, E_PET = 3.5 GPa"}
theta_e:
  phi0_rad: {value: 0.0, unit: rad, source: paper, note: "straight petiole, dropped from horizontal"}
  coeffs: {value: [0.0, 1.69, 0.0, 0.0], unit: "rad, -, 1/rad, 1/rad^2", source: notes-inferred, note: "thetaE ~ 1.69 phi at E = 3.5 GPa (notes sect. 8)"}
  range_rad: {value: [-0.9, 0.9], unit: rad, source: notes-inferred}
psi0_deg: {value: 12.0, unit: deg, source: paper, note: "psi0_A"}
# Lamina bending (lamina_model: flexible; leaf_sim.laminate, docs/model.md "Flexible laminae").
lamina:
  width_m: {value: 0.030, unit: m, source: paper, note: "blade 30 x 105 mm"}
  tip_length_m: {value: 0.010, unit: m, source: paper, note: "10 mm triangular tip; blade area 3000 mm2, centroid 50.0 mm"}
  layers:
    value:
      - {name: PET, thickness_m: 200.0e-6, e_pa: 3.75e+9, density_kg_m3: 1390.0}
      - {name: ITO, thickness_m: 100.0e-9, e_pa: 100.0e+9, density_kg_m3: 7140.0}
      - {name: silicone, thickness_m: 500.0e-6, e_pa: 3.6e+6, density_kg_m3: 1200.0}
    unit: "m, Pa, kg/m^3"
    source: inferred
    note: "stack bottom first: 200 um PET, 50-100 nm ITO, 500 um silicone (paper); E_PET 3.75 GPa as the petiole (calibrated, same film), density 1.39 g/cm3 (Mylar datasheet, found); ITO 100 GPa (paper, Cairns 2001), 7.14 g/cm3 (inferred); silicone Shore A 60: E 3.6 MPa (Gent, inferred), SG 1.2 (found). EI = 8.5e-5 N m2 (laminate_ei)"
  damping_ratio: {value: 0.05, unit: "1", source: notes-inferred, note: "first bending mode; PET/silicone laminate, not measured (drop_test --fit-lamina identifies it)"}
# The flexible model's own petiole (lamina_model: flexible only; the rigid model never reads
# this): fitted so that the flexible drop (lamina bending, distributed inertia) matches the
# frequency and log decrement of the Fig. 5 drop (docs/model.md, leaf_sim.flex_calibration).
flexible_calibration:
  e_pa:
    value: 12020600000.0
    unit: Pa
    source: 'fitted: Fig. 5 drop test, flexible model, ros2 run leaf_sim drop_test --leaf artificial
      --lamina flexible --calibrate'
    note: matches the frequency and log decrement of the rigid model's Fig. 5 drop (packaged parameters,
      3 s); 3 hinges; flexible drop 3.522 Hz (record 3.522 Hz, uncalibrated 2.722 Hz); sensitivity 3.61e+08
      Pa per 1 % of the record's frequency
  damping_nms_per_rad:
    value: 6.30895e-05
    unit: N m s/rad
    source: 'fitted: Fig. 5 drop test, flexible model, ros2 run leaf_sim drop_test --leaf artificial
      --lamina flexible --calibrate'
    note: matches the frequency and log decrement of the rigid model's Fig. 5 drop (packaged parameters,
      3 s); 3 hinges; flexible drop 3.522 Hz (record 3.522 Hz, uncalibrated 2.722 Hz); sensitivity 6.79e-07
      N m s/rad per 1 % of its log decrement
