# State of one leaf of the pair in the lumped model (Meder et al. 2022, Eq. 1-4).
# Angles are measured in the side view, counter-clockwise positive, from the horizontal.

float64 phi_rad          # rotation of the lamina about the petiole joint [rad]
float64 phi_dot_rad_s    # angular velocity [rad/s]
float64 theta_e_rad      # angle of the petiole end (lamina base) given by the beam model [rad]
float64 gamma_rad        # chord angle from the joint to the lamina centre of mass [rad]
float64 y_c_m            # vertical position of the lamina centre of mass relative to the joint [m]
float64 psi_rad          # angle of attack of the relative flow on the lamina [rad]
float64 drag_n           # aerodynamic drag on the lamina [N]
float64 lift_n           # aerodynamic lift on the lamina [N]
float64 torque_aero_nm   # aerodynamic moment about the joint [N m]

# Shape of a flexible lamina (lamina:=flexible): points from the lamina base to its tip in the
# joint frame (x along the leaves, y up) [m]. Empty for the rigid model.
float64[] lamina_x_m
float64[] lamina_y_m
