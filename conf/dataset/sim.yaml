# The simulated bearing cell (MuJoCo + the behaviour tree) as a dataset in the public
# layout: training attempts and reactive episodes from stage collect, preemptive episodes
# from stage collect_preemptive (the policy run with the detector that stage
# sim_closed_loop trained on the simulated training attempts: it plays the part of the
# authors' detector). See NOTES.md "Simulator".
name: sim
raw: data/sim/raw                       # stage collect's output
preemptive_raw: data/sim/preemptive_raw # stage collect_preemptive's output
store: data/sim/store
