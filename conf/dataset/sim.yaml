# Simulated attempts (stage collect, MuJoCo + the behaviour tree), in the dataset's layout.
# collect writes no preemptive experiment: that needs a detector (stage sim_closed_loop
# runs the preemptive policy live instead). See NOTES.md "Simulator".
name: sim
raw: data/sim/raw    # stage collect's output
store: data/sim/store
experiments: [training, reactive]
