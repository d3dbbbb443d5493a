# The simulated bearing cell (MuJoCo + the behaviour tree) as a dataset in the public
# layout: training attempts and reactive episodes from stage collect, preemptive episodes
# from stage sim_closed_loop (the policy run with the detector that stage trained on the
# simulated training attempts: it plays the part of the authors' detector). See docs/decisions/0026-*.
name: sim
raw: data/sim/raw                       # stage collect's output
preemptive_raw: data/sim/preemptive_raw # stage sim_closed_loop's output
store: data/sim/store
