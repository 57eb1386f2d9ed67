# Leaf parameters of the virtual rig's WORLD (what the virtual camera and electrometer see).
# Deliberately different from the model's defaults so the comparison has something to find;
# values marked 'virtual rig' differ, everything else is the leaf_sim default.
name: artificial
mass_kg:
  value: 0.003
  unit: kg
  source: paper
  note: total weight 3 g
lever_m:
  value: 0.05
  unit: m
  source: notes-inferred
  note: blade centroid 50 mm from the blade start (notes sect. 6)
petiole_chord_m:
  value: 0.01
  unit: m
  source: paper
  note: NMSA petiole 10 mm
lamina_length_m:
  value: 0.105
  unit: m
  source: paper
lamina_width_m:
  value: 0.03
  unit: m
  source: paper
area_m2:
  value: 0.003
  unit: m^2
  source: notes-inferred
  note: blade ~3000 mm2 (notes sect. 6)
damping_ratio:
  value: 0.05
  unit: '1'
  source: virtual rig
  note: 'world differs from the model (0.07): lower end of notes sect. 8'
petiole:
  kind: artificial
  e_pa:
    value: 4500000000.0
    unit: Pa
    source: virtual rig
    note: 'world differs from the model (3.75 GPa): biaxial PET film value (notes
      sect. 6)'
stiffness_source:
  value: petiole
  unit: '-'
  source: calibrated
  note: '''petiole'' = NMSA beam solver, ''table'' = the values below'
kt_nm_per_rad:
  value: 0.00165
  unit: N m/rad
  source: notes-inferred
  note: notes sect. 8 table, E_PET = 3.5 GPa
theta_e:
  phi0_rad:
    value: 0.0
    unit: rad
    source: paper
    note: straight petiole, dropped from horizontal
  coeffs:
    value:
    - 0.0
    - 1.69
    - 0.0
    - 0.0
    unit: rad, -, 1/rad, 1/rad^2
    source: notes-inferred
    note: thetaE ~ 1.69 phi at E = 3.5 GPa (notes sect. 8)
  range_rad:
    value:
    - -0.9
    - 0.9
    unit: rad
    source: notes-inferred
psi0_deg:
  value: 12.0
  unit: deg
  source: paper
  note: psi0_A
