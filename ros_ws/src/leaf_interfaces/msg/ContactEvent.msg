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

# Charge and energy: measured (electrical events) or predicted by the model's TENG relations
# (model events); NaN where the source does not provide them.
float64 charge_c                  # charge moved by the event [C]
float64 peak_value                # peak of the signal in the event, in peak_unit
string peak_unit                  # V, A or C
float64 energy_j                  # energy delivered into the stated load [J]
float64 load_ohm                  # load the energy refers to [Ohm]

# Where the contact happened (model and tracking; LOCATION_UNKNOWN for electrical events)
uint8 LOCATION_UNKNOWN=0
uint8 LOCATION_PETIOLE=1          # between the two petioles
uint8 LOCATION_LAMINA=2           # along the laminae, between base and tip
uint8 LOCATION_TIP=3              # a lamina tip against the other lamina
uint8 location
float64 position_along_m          # where along the artificial lamina, from its base [m] (NaN if unknown)

# False when the event comes from a state outside the model's validity (e.g. after a flip the
# beam tables are extrapolated); such events are not physics and are never counted as contacts.
bool valid true
