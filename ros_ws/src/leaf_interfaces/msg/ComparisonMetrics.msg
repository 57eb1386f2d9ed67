# Model vs measurement over a sliding window (leaf_lab compare_node).
# header.stamp: end of the window (measurement time). NaN marks a metric without data.

std_msgs/Header header
float64 window_s                    # length of the window [s]
float64 time_offset_s               # offset applied to the measurement stamps (estimated or set) [s]
uint32 samples_model
uint32 samples_measured

# Angle and centre-deflection errors
float64 rms_phi_natural_rad
float64 rms_phi_artificial_rad
float64 rms_yc_natural_m
float64 rms_yc_artificial_m

# Dominant frequency [Hz] and damping ratio [-] of each leaf's motion
float64 freq_natural_model_hz
float64 freq_natural_measured_hz
float64 freq_artificial_model_hz
float64 freq_artificial_measured_hz
float64 damping_natural_model
float64 damping_natural_measured
float64 damping_artificial_model
float64 damping_artificial_measured

# Impacts
float64 impact_rate_model_hz
float64 impact_rate_tracked_hz         # from the tracked separation
float64 impact_rate_electrical_hz      # from the electrometer events
float64 event_match_tolerance_s
float64 event_precision                # matched measured events / measured events
float64 event_recall                   # matched model events / model events
float64 phase_lag_s                    # measured lags model by this much (cross-correlation) [s]

# Outcome classes (leaf_sim.outcome names: constant_contact, multiple_impacts, separated, flip)
string outcome_model
string outcome_measured

# Contacts, charge and energy (contact episodes matched one to one; see docs/compare.md)
uint32 episodes_model
uint32 episodes_measured
float64 event_f1                       # harmonic mean of event_precision and event_recall
float64 charge_per_contact_model_c     # mean predicted charge per contact episode [C]
float64 charge_per_contact_measured_c  # mean measured charge per contact episode [C]
float64 energy_model_j                 # predicted energy into the load over the window [J]
float64 energy_measured_j              # measured energy into the load over the window [J]
float64 power_model_w                  # mean predicted power into the load [W]
float64 power_measured_w               # mean measured power into the load [W]
float64 load_ohm                       # the load the energy and power refer to [Ohm]
float64 lag_s                          # how far the comparison runs behind the newest measurement [s]
# The terms that need the electrometer's events (impact_rate_electrical_hz; with the electrical
# match source the matching: episodes, event_*, charge per contact, impact_rate_model_hz; energy
# and power of both sides) cover the window ending at T_e = header.stamp - electrical_lag_s, the
# newest end for which the electrometer's events are complete; the others end at header.stamp.
# electrical_lag_s = T - T_e: the electrical terms' window ends this much earlier [s];
# 0 = the same window, NaN = no electrical window (electrometer stale, or not yet complete)
float64 electrical_lag_s
# the measured episodes the matching used: electrical | tracked (match_source auto: electrical
# once the electrometer has sent an event)
string match_source
# where the model's episodes came from: events (its /model/contacts) | gap (none had arrived)
string model_episode_source

float64 agreement_score                # 0 (no agreement) .. 1 (perfect); definition in the README
