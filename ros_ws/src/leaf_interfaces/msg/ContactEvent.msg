# A contact onset (impact) or release (separation) between the two laminae,
# predicted by the model, seen by the tracker, or detected in the electrical signal.
# header.stamp: the time of the event (acquisition time for measurements).

uint8 IMPACT=0
uint8 SEPARATION=1

uint8 SOURCE_MODEL=0
uint8 SOURCE_TRACKING=1
uint8 SOURCE_ELECTRICAL=2

std_msgs/Header header
uint8 kind                        # IMPACT or SEPARATION
uint8 source                      # SOURCE_*
uint32 index                      # running number of events of this source since start

float64 relative_velocity_rad_s   # relative angular velocity of the laminae at the event [rad/s] (NaN if unknown)
float64 relative_velocity_mps     # relative normal velocity at the contact point [m/s] (NaN if unknown)

# Electrical events only (NaN otherwise)
float64 charge_c                  # charge moved by the event [C]
float64 peak_value                # peak of the signal in the event, in peak_unit
string peak_unit                  # V, A or C
float64 energy_j                  # energy delivered into the stated load [J]
float64 load_ohm                  # load the energy refers to [Ohm]
