# Full state of the modelled leaf pair (natural N. oleander leaf + artificial leaf on its petiole).
# header.stamp: the model time of this state (node clock; sim time when use_sim_time is true).

std_msgs/Header header

float64 t_model_s             # model time since the last reset [s]
LeafState natural
LeafState artificial

float64 gap_m                 # separation between the laminae at the contact point (>= 0 when apart) [m]
float64 penetration_rad       # angular penetration of the penalty contact (0 when apart) [rad]
float64 contact_force_n       # normal contact force (penalty spring-damper, no adhesion) [N]
bool in_contact

float64 wind_speed_mps        # free-stream wind speed U(t) acting on the pair [m/s]
float64 wind_direction_rad    # direction of the wind in the side view (0 = along +x) [rad]
float64 mu                    # artificial-leaf mass scale factor of the design sweep [-]
float64 kappa                 # artificial-petiole stiffness scale factor of the design sweep [-]

# Flexible laminae (lamina:=flexible): the gaps along the laminae. The rigid model fills
# lamina_gap_min_m = lamina_gap_mean_m = gap_m and laminae_in_contact = in_contact.
float64 lamina_gap_min_m      # smallest gap between the laminae anywhere along them [m]
float64 lamina_gap_mean_m     # overlap-area-weighted mean gap (drives the predicted TENG output) [m]
bool laminae_in_contact       # some point along the laminae (or a tip) touches the other lamina
bool petioles_in_contact      # the petioles touch (flexible model; false for the rigid one)

# Validity: false when the state is outside the model's range (beam tables extrapolated, a flip);
# invalid_reason says why ('' when valid). Such states are not reported as physics.
bool valid true
string invalid_reason
