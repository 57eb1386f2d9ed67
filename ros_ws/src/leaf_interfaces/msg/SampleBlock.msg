# A block of uniformly sampled instrument readings (never one message per sample).
# header.stamp: acquisition time of values[0]; sample i was taken at stamp + i * sample_period_s.

uint8 FLAG_OK=0
uint8 FLAG_OVERFLOW=1        # instrument reported overflow (9.9E37)
uint8 FLAG_ZERO_CHECK=2      # zero check was on (9.91E37)
uint8 FLAG_INTERPOLATED=3    # filled in by the driver (gap in timestamps)

std_msgs/Header header
string source                # instrument / channel, e.g. "6517B:GPIB0::27::INSTR" or "scope:CHAN1"
string quantity              # voltage | current | charge | resistance
string unit                  # V | A | C | Ohm
float64 sample_period_s      # [s]
uint64 first_index           # index of values[0] in the stream since start
float64[] values             # in unit; NaN where flags != FLAG_OK
uint8[] flags                # empty when every sample is FLAG_OK, else one per value
uint32 events_published      # contact events this publisher had sent on its events topic when it
                             # sent this block (the ones these samples complete come first); a
                             # subscriber holding fewer has not yet got them all. 0: no detection
