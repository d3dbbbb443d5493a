"""The model zoo: every window classifier through one protocol, decision rules chosen
by cross-validated predicted makespan on the training experiment only. Each model's
parameters and training are `preempt.training.zoo_params` and stage `zoo_train@NAME`.

- `evaluate`: traces, rule selection and the reactive verification, per model;
- `stage`: command `zoo` (DVC stage `zoo`): the table, the winner, the results rows.
"""
