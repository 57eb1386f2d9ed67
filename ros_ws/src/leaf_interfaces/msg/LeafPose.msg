# Derived kinematics of one leaf in one frame (from its tip, centre and base markers).

bool valid
float64 chord_angle_rad      # angle of base->tip chord from the world x axis [rad]
float64 lamina_angle_rad     # angle of base->centre line from the world x axis (comparable to phi) [rad]
float64 y_c_m                # vertical position of the lamina centre relative to the calibrated origin [m]
float64 deflection_m         # vertical deflection of the lamina centre from its first valid frame [m]
