# A measured or commanded wind sample (anemometer).
# header.stamp: acquisition time.

std_msgs/Header header
float64 speed_mps          # free-stream speed [m/s]
float64 direction_rad      # direction in the side view, 0 = along +x [rad]
