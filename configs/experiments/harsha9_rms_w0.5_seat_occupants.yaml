# The seat-constrained Eq. 7 cell on harsha9 for three occupants: 5th-percentile female,
# 50th- and 95th-percentile male body masses (the Hybrid III crash-dummy family). Each
# occupant's five segment masses are the model's scaled by body_mass / reference_body_mass;
# stiffness, damping, head inertia and geometry are the nominal model's (a simplification:
# a real smaller person is also less stiff). The objective is the mean over the occupants,
# each constraint the worst case (every occupant must be within the limits).
#
# Figures: NHTSA, "Hybrid III 50th Percentile Male" (49 CFR Part 572 Subpart E), 172.3 lb =
# 78.2 kg; NHTSA, "Hybrid III 5th Percentile Female" (Part 572 Subpart O), 108.0 lb = 49.0 kg;
# Hybrid III 95th percentile male, 223 lb = 101.2 kg (NHTSA / Humanetics).
# The model's five segment masses total 63.04 kg: the mass the seat carries, without the
# lower legs and feet (16.6% of the Hybrid III 5th female's weight in NHTSA's segment
# table); 78.2 kg x (1 - 0.166) = 65.2 kg, within 4% of 63.04 kg. So the nominal model is
# read as the 50th-percentile male: reference_body_mass 78.2 kg (an assumption: the paper
# gives no body mass).
extends: harsha9_rms_w0.5_seat.yaml
name: harsha9_rms_w0.5_seat_occupants
description: "Eq. 7 with the seat limits, for 5th female, 50th and 95th male body masses"
occupants:
  reference_body_mass: 78.2
  aggregate: mean
  source: "NHTSA Hybrid III family: 5th female 108.0 lb, 50th male 172.3 lb, 95th male 223 lb"
  members:
    female_5th: {body_mass: 49.0, description: "Hybrid III 5th percentile female, 108.0 lb"}
    male_50th: {body_mass: 78.2, description: "Hybrid III 50th percentile male, 172.3 lb"}
    male_95th: {body_mass: 101.2, description: "Hybrid III 95th percentile male, 223 lb"}
