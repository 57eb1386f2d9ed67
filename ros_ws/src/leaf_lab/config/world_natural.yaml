# Leaf parameters of the virtual rig's WORLD (what the virtual camera and electrometer see).
# Deliberately different from the model's defaults so the comparison has something to find;
# values marked 'virtual rig' differ, everything else is the leaf_sim default.
name: natural
mass_kg:
  value: 0.0012
  unit: kg
  source: notes-inferred
  note: 'notes sect. 1/6: m_l 1.1-1.4 g from safety factor; 0.0026 m2 x 0.45 mm x
    1000 kg/m3'
lever_m:
  value: 0.065
  unit: m
  source: notes-inferred
  note: l = half lamina length 0.13 m / 2 (notes sect. 8)
petiole_chord_m:
  value: 0.005
  unit: m
  source: calibrated
  note: 'lP; notes sect. 8/10: 5 mm gives ~5 Hz with d = 3 mm (range 3-10 mm, VicFlora)'
lamina_length_m:
  value: 0.13
  unit: m
  source: paper
  note: 0.13 x 0.02 m leaf
lamina_width_m:
  value: 0.02
  unit: m
  source: paper
area_m2:
  value: 0.0026
  unit: m^2
  source: paper
  note: S = 0.13 x 0.02 m (drag check)
damping_ratio:
  value: 0.1
  unit: '1'
  source: notes-inferred
  note: zeta_N ~ 0.1 (notes sect. 8); R = 2 zeta sqrt(K_eff Jt)
petiole:
  kind: natural
  d_m:
    value: 0.0033
    unit: m
    source: virtual rig
    note: 'world differs from the model (3.0 mm): within 3.0-3.5 mm of notes sect.
      1'
  e_pa:
    value: 20000000.0
    unit: Pa
    source: paper
    note: E = 20 MPa after Ciupak et al. 2019
  orientation:
    value: vertical_to_horizontal
    unit: '-'
    source: calibrated
    note: 'arc orientation MISSING in the paper; notes sect. 10: vertical-to-horizontal
      keeps A resting on N'
stiffness_source:
  value: petiole
  unit: '-'
  source: calibrated
  note: '''petiole'' = NMSA beam solver, ''table'' = the values below'
kt_nm_per_rad:
  value: 0.0037
  unit: N m/rad
  source: notes-inferred
  note: notes sect. 8, d = 3 mm, lP = 5 mm
theta_e:
  phi0_rad:
    value: 0.7853981634
    unit: rad
    source: notes-inferred
    note: unloaded chord angle of a vertical->horizontal quarter arc
  coeffs:
    value:
    - 0.0
    - 1.9
    - 0.0
    - 0.0
    unit: rad, -, 1/rad, 1/rad^2
    source: notes-inferred
    note: thetaE = sum c_k (phi - phi0)^k
  range_rad:
    value:
    - -0.6
    - 1.6
    unit: rad
    source: notes-inferred
    note: polynomial used inside, linear extrapolation outside
psi0_deg:
  value: 6.0
  unit: deg
  source: paper
  note: initial angle between leaf and flow, psi0_N
