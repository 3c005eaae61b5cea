# Offline target-stability study (eval::StudyOptions). Paper Sec. IV and MACHINE-FACTS.md's
# benchmark configuration.
# A jump is an adjacent-valid-frame XY change above this [m] ("switch distance").
jump_threshold_m: 0.10
# Jumps above this are also counted separately [m] ("maximum target jump considered").
max_jump_m: 0.30
