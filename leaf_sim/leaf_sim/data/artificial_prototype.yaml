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
