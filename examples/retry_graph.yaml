# A retry loop with an unrecoverable failure (docs/formats.md#retry-graph):
# grasp, then insert; a failed grasp retries, a failed insertion retries too, but 2 % of
# insertions jam the part (Broken: the episode ends without a success).
#   preempt makespan graph examples/retry_graph.yaml --given Done
name: grasp and insert, with jams
start: Run
states:
  - {name: Run}                                   # the decision point: dwell 0
  - {name: Grasp, dwell_s: 6.0}
  - {name: Insert, dwell_s: 14.0}
  - {name: Done, absorbing: true, label: success}
  - {name: Broken, absorbing: true, label: jammed part}
edges:                  # every edge: src, dst, prob, kind (success | failure | negative | catastrophic)
  - {src: Run, dst: Grasp, prob: 1.0, kind: success}
  - {src: Grasp, dst: Insert, prob: 0.9, kind: success}
  - {src: Grasp, dst: Run, prob: 0.1, kind: failure}
  - {src: Insert, dst: Done, prob: 0.7, kind: success}
  - {src: Insert, dst: Run, prob: 0.28, kind: failure}
  - {src: Insert, dst: Broken, prob: 0.02, kind: catastrophic}
