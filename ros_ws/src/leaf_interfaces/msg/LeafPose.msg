# Derived kinematics of one leaf in one frame, from its base (petiole end P), centre (C) and
# tip markers, in the calibrated world frame whose origin is the petiole joint O (x along the
# leaves, y up). The model counterparts are in LeafState.

bool valid
float64 lamina_angle_rad     # angle of the base->tip line from +x (model: theta_e) [rad]
float64 chord_angle_rad      # angle of the origin->centre line, atan2(y_c, x_c) (model: gamma) [rad]
float64 x_c_m                # horizontal position of the lamina centre C [m]
float64 y_c_m                # vertical position of the lamina centre C (model: y_c) [m]
float64 deflection_m         # y_c minus its value in the first valid frame [m]
